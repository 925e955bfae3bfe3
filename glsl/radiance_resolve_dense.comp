#version 450
// Adds one light's injected radiance to each voxel: the area-weighted mean of its texels.
#extension GL_GOOGLE_include_directive : require
#include "radiance_dense.glsl"
#include "radiance_sums.glsl"

void main() {
    ivec3 voxel;
    if (!level_voxel(push.leaf_level, voxel)) {
        return;
    }
    vec4 sums = injected_sums(slot_of(voxel));
    if (sums.w > 0.0) {
        vec4 value = imageLoad(leaves, voxel);
        value.rgb += sums.rgb * (push.radiance_scale / sums.w);
        imageStore(leaves, voxel, value);
        if ((push.flags & VOXGI_RADIANCE_LIT_SIDE_LOBES) != 0u) {
            vec3 lobe = injected_lobe(slot_of(voxel)) * (push.radiance_scale / sums.w);
            imageStore(lobes, voxel, imageLoad(lobes, voxel) + vec4(lobe, 0.0));
        }
    }
}
