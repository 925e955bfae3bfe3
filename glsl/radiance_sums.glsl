// A light's injected sums for one slot, as the resolve passes read them: the push constants'
// `sum_sets` accumulator sets from `sum_set` added up (one set, or one per view of the light
// where the sums are kept per view), from the light's fixed-point units. Include after the
// header that declares sum_red, sum_green, sum_blue, sum_weight and sum_lobe.
#ifndef VOXGI_RADIANCE_SUMS
#define VOXGI_RADIANCE_SUMS

// xyz: Σ weight × radiance; w: Σ weight.
vec4 injected_sums(uint slot) {
    u64vec4 total = u64vec4(0ul);
    for (uint set = push.sum_set; set < push.sum_set + push.sum_sets; ++set) {
        uint i = set * push.sum_stride + slot;
        total += u64vec4(sum_red[i], sum_green[i], sum_blue[i], sum_weight[i]);
    }
    // Every set's sum is a sum of non-negative contributions, so below 2^63.
    return vec4(i64vec4(total)) / push.sum_scale.xxxy;
}

// Σ weight × lit-side lobe (inject_light_body.glsl), three sums per slot, read like
// injected_sums. The components have either sign: fixed-point ones add in two's complement.
vec3 injected_lobe(uint slot) {
    u64vec3 total = u64vec3(0ul);
    for (uint set = push.sum_set; set < push.sum_set + push.sum_sets; ++set) {
        uint i = 3u * (set * push.sum_stride + slot);
        total += u64vec3(sum_lobe[i], sum_lobe[i + 1u], sum_lobe[i + 2u]);
    }
    return vec3(i64vec3(total)) / push.sum_scale.x;
}

#endif
