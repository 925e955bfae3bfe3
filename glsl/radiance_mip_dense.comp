#version 450
// Filters level `push.level` of face `push.face`'s pyramid from the level below (the leaves, or
// the face's finer mip; see filter_children): premultiplied by opacity.
#extension GL_GOOGLE_include_directive : require
#include "radiance_dense.glsl"

// The pyramid's faces and the one this pipeline filters: constants, so that the filter indexes
// its 8 children with constants (see radiance_mip_octree.comp).
layout(constant_id = 0) const uint MIP_FACES = 6u;
layout(constant_id = 1) const uint MIP_FACE = 0u;
// Whether the level below is the leaves: the lobe face of lobed radiance then filters the
// voxels' lobes (lobe_face_value in radiance_types.glsl).
layout(constant_id = 2) const bool MIP_FROM_LEAVES = false;

void main() {
    ivec3 voxel;
    if (!level_voxel(push.level, voxel)) {
        return;
    }
    vec4 children[8];
    for (int j = 0; j < 8; ++j) {
        ivec3 child = voxel * 2 + ivec3(j & 1, (j >> 1) & 1, j >> 2);
        children[j] = imageLoad(finer, child);
        if (MIP_FROM_LEAVES && MIP_FACE == VOXGI_LOBE_FACE) {
            children[j] = lobe_face_value(imageLoad(lobes, child).xyz, children[j]);
        }
    }
    imageStore(coarser, voxel, filter_children(children, MIP_FACE, MIP_FACES));
}
