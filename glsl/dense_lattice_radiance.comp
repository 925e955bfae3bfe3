#version 450
// The radiance lattice of the dense grid (see dense_lattice_body.glsl).
#extension GL_GOOGLE_include_directive : require
#define LATTICE_FORMAT rgba16f
layout(set = 0, binding = 0, rgba16f) uniform readonly image3D leaves;
// The voxels' lit-side lobes, read for the lobe face of lobed radiance (VOXGI_LOBED_FACES).
layout(set = 0, binding = 3, rgba16f) uniform readonly image3D lobes;
vec4 leaf_value(ivec3 voxel);
vec4 stored_value(vec4 texel);
#include "dense_lattice_body.glsl"

vec4 leaf_value(ivec3 voxel) {
    vec4 value = imageLoad(leaves, voxel);
    return LATTICE_FACE == VOXGI_LOBE_FACE ? lobe_face_value(imageLoad(lobes, voxel).xyz, value) : value;
}

vec4 stored_value(vec4 texel) {
    return texel;
}
