#version 450
// Starts the leaves' radiance over: none, with the voxel's opacity (1 where occupied), and their
// lit-side lobes where the storage keeps them.
#extension GL_GOOGLE_include_directive : require
#include "radiance_dense.glsl"

void main() {
    ivec3 voxel;
    if (level_voxel(push.leaf_level, voxel)) {
        imageStore(leaves, voxel, vec4(0.0, 0.0, 0.0, occupied(voxel) ? 1.0 : 0.0));
        if ((push.flags & VOXGI_RADIANCE_LIT_SIDE_LOBES) != 0u) {
            imageStore(lobes, voxel, vec4(0.0));
        }
    }
}
