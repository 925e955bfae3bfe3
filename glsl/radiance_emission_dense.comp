#version 450
// Adds each occupied voxel's emitted radiance (its fragments' mean emission).
#extension GL_GOOGLE_include_directive : require
#include "radiance_dense.glsl"

void main() {
    ivec3 voxel;
    if (!level_voxel(push.leaf_level, voxel) || !occupied(voxel)) {
        return;
    }
    uint count = imageLoad(fragment_count, voxel).x;
    if (count == 0u) {
        return;
    }
    vec3 sum = vec3(imageLoad(emission_sum[0], voxel).x, imageLoad(emission_sum[1], voxel).x,
                    imageLoad(emission_sum[2], voxel).x);
    vec4 value = imageLoad(leaves, voxel);
    value.rgb += sum / (float(count) * float(VOXGI_ATTRIBUTE_QUANTIZATION)) * push.emission_scale;
    imageStore(leaves, voxel, value);
}
