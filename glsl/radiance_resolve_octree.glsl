// Adds one light's injected radiance to each leaf: the area-weighted mean of its texels, from
// its fixed-point sums (radiance_resolve_octree.comp).
#include "radiance_octree.glsl"
#include "radiance_sums.glsl"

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
