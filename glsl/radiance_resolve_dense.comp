#version 450
// Adds one light's injected radiance to each voxel: the area-weighted mean of its texels.
#extension GL_GOOGLE_include_directive : require
#include "radiance_dense.glsl"

void main() {
    ivec3 voxel;
    if (!level_voxel(push.leaf_level, voxel)) {
        return;
    }
    uint slot = slot_of(voxel);
    float weight = sum_weight[slot];
    if (weight > 0.0) {
        vec4 value = imageLoad(leaves, voxel);
        value.rgb += vec3(sum_red[slot], sum_green[slot], sum_blue[slot]) * (push.radiance_scale / weight);
        imageStore(leaves, voxel, value);
    }
}
