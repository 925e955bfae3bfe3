#version 450
// Casts a batch of rays through the octree: primary rays for pictures, and the rays the tests
// compare with the CPU reference DDA.
#extension GL_GOOGLE_include_directive : require
#include "constants.glsl"
#include "device_arrays.glsl"

struct RaycastRay {
    vec3 origin;       // grid units
    uint level;        // cells of this level count as the surface
    vec3 direction;
    float max_t;
};

struct RaycastHit {
    float t;
    uint node;         // 0xffffffff for a miss
    uint level;
    uint steps;
    uint cell_x;
    uint cell_y;
    uint cell_z;
    uint exhausted;
};

layout(push_constant) uniform RaycastPush {
    uint ray_count;
    uint leaf_level;
    UintArray nodes;
} push;

layout(set = 0, binding = 0) readonly buffer Rays { RaycastRay rays[]; };
layout(set = 0, binding = 1) writeonly buffer Hits { RaycastHit hits[]; };

#include "octree_nodes.glsl"
#include "octree_trace.glsl"

layout(local_size_x = VOXGI_OCTREE_LOCAL_SIZE) in;

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= push.ray_count) {
        return;
    }
    RaycastRay ray = rays[i];
    TraceResult r = trace_octree(ray.origin, ray.direction, ray.level, push.leaf_level, ray.max_t);
    hits[i] = RaycastHit(r.t, r.hit ? r.node : 0xffffffffu, r.level, r.steps, r.cell.x, r.cell.y, r.cell.z,
                         r.exhausted ? 1u : 0u);
}
