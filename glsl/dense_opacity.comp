#version 450
// The dense grid's directional opacity (opacity.glsl): level `push.level` of one axis's
// pyramid (mip m holds level leaf_level - 1 - m) from the level below, the occupancy bits for
// the first level above the leaves, the axis's finer mip above that.
#extension GL_GOOGLE_include_directive : require
#include "constants.glsl"
#include "opacity.glsl"

layout(push_constant) uniform DenseOpacityPush {
    uint level;
    uint leaf_level;
} push;

// The axis this pipeline filters along and whether the level below is the leaves: constants,
// so that the filter indexes its 8 children with constants (indexed at run time, llvmpipe keeps
// the array in memory) and only one source is loaded (llvmpipe runs both sides of a branch).
layout(constant_id = 0) const uint OPACITY_AXIS = 0u;
layout(constant_id = 1) const bool OPACITY_FROM_LEAVES = false;

layout(set = 0, binding = 0, r32ui) uniform readonly uimage3D occupancy;
layout(set = 0, binding = 1, r8) uniform readonly image3D finer;
layout(set = 0, binding = 2, r8) uniform writeonly image3D coarser;

layout(local_size_x = 4, local_size_y = 4, local_size_z = 4) in;

float occupied(ivec3 voxel) {
    uint word = imageLoad(occupancy, ivec3(voxel.x / int(VOXGI_OCCUPANCY_BITS_PER_WORD), voxel.yz)).x;
    return float((word >> uint(voxel.x % int(VOXGI_OCCUPANCY_BITS_PER_WORD))) & 1u);
}

void main() {
    ivec3 cell = ivec3(gl_GlobalInvocationID);
    if (any(greaterThanEqual(cell, ivec3(1 << push.level)))) {
        return;
    }
    float children[8];
    for (int c = 0; c < 8; ++c) {
        ivec3 child = cell * 2 + ivec3(c & 1, (c >> 1) & 1, c >> 2);
        children[c] = OPACITY_FROM_LEAVES ? occupied(child) : imageLoad(finer, child).r;
    }
    imageStore(coarser, cell, vec4(filter_axis_opacity(children, OPACITY_AXIS)));
}
