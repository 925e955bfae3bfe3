// Push constants of the dense mip pyramid's passes (dense_mips.comp, dense_probe.comp); twin
// of `DenseMipPush` in src/passes/dense_mips.rs.
#ifndef VOXGI_DENSE_MIP_PUSH
#define VOXGI_DENSE_MIP_PUSH

layout(push_constant) uniform DenseMipPush {
    uint level;
    uint leaf_level;
    uint running_mean;  // 1: albedo_mean holds packed RGBA8 means, count in alpha; 0: albedo_sums
    uint sum_fields;    // words per voxel of the albedo's sum record
} push;

#endif
