#version 450
// Adds each occupied voxel's emitted radiance (its fragments' mean emission: exact sums over the
// count, or the packed running mean).
#extension GL_GOOGLE_include_directive : require
#include "radiance_dense.glsl"
#include "dense_sums.glsl"

void main() {
    ivec3 voxel;
    if (!level_voxel(push.leaf_level, voxel) || !occupied(voxel)) {
        return;
    }
    vec3 mean;
    if (push.running_mean != 0u) {
        uint packed = imageLoad(emission_mean, voxel).x;
        if ((packed >> 24u) == 0u) {
            return;
        }
        mean = vec3(uvec3(packed, packed >> 8u, packed >> 16u) & 0xffu) / 255.0;
    } else {
        uint count = imageLoad(fragment_count, voxel).x;
        if (count == 0u) {
            return;
        }
        vec3 sum = vec3(DENSE_SUMS(emission_sums, 3u * slot_of(voxel)));  // a record of its own
        mean = sum / (float(count) * float(VOXGI_ATTRIBUTE_QUANTIZATION));
    }
    vec4 value = imageLoad(leaves, voxel);
    value.rgb += mean * (push.emission_scale * push.radiance_scale);
    imageStore(leaves, voxel, value);
}
