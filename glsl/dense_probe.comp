#version 450
// Samples the dense mip pyramid at given points and levels, through the same interface as
// octree_probe.comp: for tests, tools and the comparison of the two structures.
#extension GL_GOOGLE_include_directive : require
#include "constants.glsl"

#include "dense_mip_push.glsl"

layout(set = 0, binding = 0) uniform sampler3D dense_mips;
layout(set = 0, binding = 1) readonly buffer Probes { uint probe_count; uint pad0; uint pad1; uint pad2; vec4 probes[]; };
layout(set = 0, binding = 2) writeonly buffer ProbeResults { vec4 probe_results[]; };

#include "dense_sample.glsl"

layout(local_size_x = VOXGI_OCTREE_LOCAL_SIZE) in;

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= probe_count) {
        return;
    }
    vec4 probe = probes[i];  // xyz: position in grid units, w: level
    probe_results[i] = sample_voxels(dense_mips, probe.xyz, uint(probe.w), push.leaf_level);
}
