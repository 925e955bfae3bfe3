#version 450
// Samples the brick pool at given points and levels: for tests and tools.
#include "octree_common.glsl"

layout(set = 1, binding = 0) uniform sampler3D brick_sampler;
layout(set = 1, binding = 1) readonly buffer Probes { uint probe_count; uint pad0; uint pad1; uint pad2; vec4 probes[]; };
layout(set = 1, binding = 2) writeonly buffer ProbeResults { vec4 probe_results[]; };

#include "octree_sample.glsl"

layout(local_size_x = VOXGI_OCTREE_LOCAL_SIZE) in;

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= probe_count) {
        return;
    }
    vec4 probe = probes[i];  // xyz: position in grid units, w: level
    probe_results[i] = sample_voxels(brick_sampler, probe.xyz, uint(probe.w), push.leaf_level);
}
