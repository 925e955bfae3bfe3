#version 450
// The dense grid's mip pyramid in the octree's terms: at the leaf level each occupied voxel's
// mean albedo with opacity 1; above it, the mean of the 8 cells below (premultiplied albedo and
// opacity), quantized exactly as the octree's node values are.
#extension GL_GOOGLE_include_directive : require
#include "constants.glsl"
#include "quantize.glsl"
#include "dense_sums.glsl"

#include "dense_mip_push.glsl"

layout(set = 0, binding = 0, r32ui) uniform readonly uimage3D occupancy;
layout(set = 0, binding = 1, r32ui) uniform readonly uimage3D fragment_count;
layout(set = 0, binding = 2, r32ui) uniform readonly uimage3D albedo_mean;
layout(set = 0, binding = 3, rgba8) uniform readonly image3D finer;
layout(set = 0, binding = 4, rgba8) uniform writeonly image3D coarser;
// The voxels' sum records (dense_sums.glsl), voxel x + n (y + n z), albedo first in each.
layout(set = 0, binding = 5, rgba32ui) uniform readonly uimageBuffer albedo_sums;

layout(local_size_x = 4, local_size_y = 4, local_size_z = 4) in;

// Stores a value rounded the way pack_rgba8 rounds: q / 255 converts back to exactly q.
void store_quantized(ivec3 texel, vec4 value) {
    uvec4 q = uvec4(quantize(value.x), quantize(value.y), quantize(value.z), quantize(value.w));
    imageStore(coarser, texel, vec4(q) / float(VOXGI_ATTRIBUTE_QUANTIZATION));
}

void main() {
    ivec3 texel = ivec3(gl_GlobalInvocationID);
    int size = 1 << push.level;
    if (any(greaterThanEqual(texel, ivec3(size)))) {
        return;
    }
    if (push.level == push.leaf_level) {
        uint word = imageLoad(occupancy, ivec3(texel.x / int(VOXGI_OCCUPANCY_BITS_PER_WORD), texel.yz)).x;
        bool occupied = ((word >> uint(texel.x % int(VOXGI_OCCUPANCY_BITS_PER_WORD))) & 1u) != 0u;
        if (push.running_mean != 0u) {
            uint packed = imageLoad(albedo_mean, texel).x;
            bool averaged = occupied && (packed >> 24u) != 0u;
            vec3 mean = vec3(uvec3(packed, packed >> 8u, packed >> 16u) & 0xffu) / 255.0;
            imageStore(coarser, texel, averaged ? vec4(mean, 1.0) : vec4(0.0));
            return;
        }
        uint count = imageLoad(fragment_count, texel).x;
        if (!occupied || count == 0u) {
            imageStore(coarser, texel, vec4(0.0));
            return;
        }
        float scale = 1.0 / (float(count) * float(VOXGI_ATTRIBUTE_QUANTIZATION));
        uint slot = uint(texel.x + size * (texel.y + size * texel.z));
        vec3 albedo = vec3(DENSE_SUMS(albedo_sums, push.sum_fields * slot));
        store_quantized(texel, vec4(albedo * scale, 1.0));
        return;
    }
    vec4 sum = vec4(0.0);
    for (int j = 0; j < 8; ++j) {
        sum += imageLoad(finer, texel * 2 + ivec3(j & 1, (j >> 1) & 1, j >> 2));
    }
    store_quantized(texel, sum / 8.0);
}
