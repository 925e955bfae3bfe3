#version 450
// Starts the leaves' radiance over: none, with the voxel's opacity (1 where occupied).
#extension GL_GOOGLE_include_directive : require
#include "radiance_dense.glsl"

void main() {
    ivec3 voxel;
    if (level_voxel(push.leaf_level, voxel)) {
        imageStore(leaves, voxel, vec4(0.0, 0.0, 0.0, occupied(voxel) ? 1.0 : 0.0));
    }
}
