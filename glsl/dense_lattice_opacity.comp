#version 450
// The directional opacity lattice of the dense grid (see dense_lattice_body.glsl), in red.
#extension GL_GOOGLE_include_directive : require
#define LATTICE_FORMAT r8
layout(set = 0, binding = 0, r32ui) uniform readonly uimage3D occupancy;
vec4 leaf_value(ivec3 voxel);
vec4 stored_value(vec4 texel);
#include "dense_lattice_body.glsl"

// Opacity images hold it in red; compositing reads alpha.
vec4 stored_value(vec4 texel) {
    return vec4(texel.r, 0.0, 0.0, texel.r);
}

vec4 leaf_value(ivec3 voxel) {
    uint word = imageLoad(occupancy, ivec3(voxel.x / int(VOXGI_OCCUPANCY_BITS_PER_WORD), voxel.yz)).x;
    float occupied = float((word >> uint(voxel.x % int(VOXGI_OCCUPANCY_BITS_PER_WORD))) & 1u);
    return vec4(occupied, 0.0, 0.0, occupied);
}
