#version 450
// Adds one light's injected radiance to each leaf: the area-weighted mean of its texels.
#extension GL_GOOGLE_include_directive : require
#include "radiance_octree.glsl"
#include "radiance_sums.glsl"

void main() {
    if (level_node(push.leaf_level) == INVALID_NODE) {
        return;
    }
    uint slot = gl_GlobalInvocationID.x;
    vec4 sums = injected_sums(slot);
    if (sums.w > 0.0) {
        push.leaf_radiance.at[slot].rgb += sums.rgb * (push.radiance_scale / sums.w);
    }
}
