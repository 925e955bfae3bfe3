// Adds one light's injected radiance to each leaf: the area-weighted mean of its texels
// (radiance_resolve_octree.comp, and radiance_resolve_octree_fixed.comp for sums kept per view).
#include "radiance_octree.glsl"
#include "radiance_sums.glsl"

// Σ weight × lobe (inject_light_body.glsl), three sums per slot, read like injected_sums
// (radiance_sums.glsl). The components have either sign: fixed-point ones add in two's complement.
vec3 injected_lobe(uint slot) {
#ifdef VOXGI_FIXED_POINT_SUMS
    u64vec3 total = u64vec3(0ul);
    for (uint set = push.sum_set; set < push.sum_set + push.sum_sets; ++set) {
        uint i = 3u * (set * push.sum_stride + slot);
        total += u64vec3(sum_lobe[i], sum_lobe[i + 1u], sum_lobe[i + 2u]);
    }
    return vec3(i64vec3(total)) / push.sum_scale.x;
#else
    vec3 total = vec3(0.0);
    for (uint set = push.sum_set; set < push.sum_set + push.sum_sets; ++set) {
        uint i = 3u * (set * push.sum_stride + slot);
        total += vec3(sum_lobe[i], sum_lobe[i + 1u], sum_lobe[i + 2u]);
    }
    return total;
#endif
}

void main() {
    uint node = level_node(push.leaf_level);
    if (node == INVALID_NODE) {
        return;
    }
    uint slot = leaf_slot(node);
    vec4 sums = injected_sums(slot);
    if (sums.w > 0.0) {
        push.leaf_radiance.at[slot].rgb += sums.rgb * (push.radiance_scale / sums.w);
        if ((push.flags & VOXGI_RADIANCE_LIT_SIDE_LOBES) != 0u) {
            leaf_lobes[slot].xyz += injected_lobe(slot) * (push.radiance_scale / sums.w);
        }
    }
}
