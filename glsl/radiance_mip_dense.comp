#version 450
// Filters level `push.level` of face `push.face`'s pyramid from the level below (the leaves, or
// the face's finer mip; see filter_children): premultiplied by opacity.
#extension GL_GOOGLE_include_directive : require
#include "radiance_dense.glsl"

void main() {
    ivec3 voxel;
    if (!level_voxel(push.level, voxel)) {
        return;
    }
    vec4 children[8];
    for (int j = 0; j < 8; ++j) {
        children[j] = imageLoad(finer, voxel * 2 + ivec3(j & 1, (j >> 1) & 1, j >> 2));
    }
    imageStore(coarser, voxel, filter_children(children, push.face, push.faces));
}
