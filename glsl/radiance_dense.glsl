// The dense grid's radiance (premultiplied by opacity, and the opacity): an RGBA16F image of the
// leaves (isotropic), one pyramid per face from level leaf_level - 1 up (mip m holds level
// leaf_level - 1 - m; see filter_children), and the voxels' injection accumulators. Shared by
// the radiance_*_dense.comp passes, which all use this one set.
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_shader_explicit_arithmetic_types_int64 : require
#include "constants.glsl"
#include "radiance_types.glsl"

// The injection sums are 64-bit fixed point (see inject_light_body.glsl).

layout(set = 0, binding = 0, r32ui) uniform readonly uimage3D occupancy;
layout(set = 0, binding = 1, r32ui) uniform readonly uimage3D fragment_count;
layout(set = 0, binding = 2, r32ui) uniform readonly uimage3D emission_mean;  // packed running mean
layout(set = 0, binding = 3) readonly buffer SumRed { uint64_t sum_red[]; };
layout(set = 0, binding = 4) readonly buffer SumGreen { uint64_t sum_green[]; };
layout(set = 0, binding = 5) readonly buffer SumBlue { uint64_t sum_blue[]; };
layout(set = 0, binding = 6) readonly buffer SumWeight { uint64_t sum_weight[]; };
layout(set = 0, binding = 7, rgba16f) uniform image3D leaves;
layout(set = 0, binding = 8, rgba16f) uniform readonly image3D finer;
layout(set = 0, binding = 9, rgba16f) uniform writeonly image3D coarser;
// The voxels' emission sums (dense_sums.glsl), voxel slot_of(voxel).
layout(set = 0, binding = 10, rgba32ui) uniform readonly uimageBuffer emission_sums;
// The lit-side lobes' injection sums (three per voxel) and each voxel's lobe (xyz), where the
// storage keeps them (RenderSettings::lit_side_lobes; placeholders otherwise).
layout(set = 0, binding = 11) readonly buffer SumLobe { uint64_t sum_lobe[]; };
layout(set = 0, binding = 12, rgba16f) uniform image3D lobes;

layout(local_size_x = 4, local_size_y = 4, local_size_z = 4) in;

// This invocation's voxel of level `level`, or false past the level's edge.
bool level_voxel(uint level, out ivec3 voxel) {
    voxel = ivec3(gl_GlobalInvocationID);
    return all(lessThan(voxel, ivec3(1 << level)));
}

bool occupied(ivec3 voxel) {
    uint word = imageLoad(occupancy, ivec3(voxel.x / int(VOXGI_OCCUPANCY_BITS_PER_WORD), voxel.yz)).x;
    return ((word >> uint(voxel.x % int(VOXGI_OCCUPANCY_BITS_PER_WORD))) & 1u) != 0u;
}

uint slot_of(ivec3 voxel) {
    uint n = 1u << push.leaf_level;
    return uint(voxel.x) + n * (uint(voxel.y) + n * uint(voxel.z));
}
