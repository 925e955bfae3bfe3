#version 450
// Adds one light's injected radiance to each leaf: the area-weighted mean of its texels.
#extension GL_GOOGLE_include_directive : require
#include "radiance_octree.glsl"

void main() {
    if (level_node(push.leaf_level) == INVALID_NODE) {
        return;
    }
    uint slot = gl_GlobalInvocationID.x;
    float weight = sum_weight[slot];
    if (weight > 0.0) {
        push.leaf_radiance.at[slot].rgb += vec3(sum_red[slot], sum_green[slot], sum_blue[slot]) * (push.radiance_scale / weight);
    }
}
