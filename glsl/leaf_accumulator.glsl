// A leaf accumulator word (see LEAF_COUNT_BITS in src/gpu_constants.rs): the count of claimed
// fragments in its low VOXGI_LEAF_COUNT_BITS bits (in the count-and-albedo word; 0 in the
// others), then the red, green and blue sums of 8-bit quantized values, VOXGI_LEAF_SUM_BITS
// bits each. Below the count limit no field carries into the next, so one 64-bit add adds them
// all. A count-and-albedo word whose count field reads VOXGI_LEAF_MOVED holds the index of the
// leaf's crowded slot above it instead: VOXGI_CROWDED_LEAF_WORDS words of 32-bit field pairs.
// Needs GL_EXT_shader_explicit_arithmetic_types_int64 (octree_common.glsl enables it).
#ifndef VOXGI_LEAF_ACCUMULATOR
#define VOXGI_LEAF_ACCUMULATOR

const uint LEAF_SUM_MASK = (1u << VOXGI_LEAF_SUM_BITS) - 1u;

uint leaf_sum_shift(uint channel) {
    return VOXGI_LEAF_COUNT_BITS + channel * VOXGI_LEAF_SUM_BITS;
}

// The red, green and blue channels of a packed RGBA8 value.
uvec3 rgb_channels(uint packed_rgba8) {
    return (uvec3(packed_rgba8) >> uvec3(0u, 8u, 16u)) & 0xffu;
}

// What 8-bit channels add to an accumulator word's sums.
uint64_t leaf_sums_of(uvec3 rgb) {
    return (uint64_t(rgb.r) << leaf_sum_shift(0u)) | (uint64_t(rgb.g) << leaf_sum_shift(1u))
         | (uint64_t(rgb.b) << leaf_sum_shift(2u));
}

uint leaf_count(uint64_t word) {
    return uint(word) & ((1u << VOXGI_LEAF_COUNT_BITS) - 1u);
}

uvec3 leaf_sums(uint64_t word) {
    return uvec3(uint(word >> leaf_sum_shift(0u)), uint(word >> leaf_sum_shift(1u)), uint(word >> leaf_sum_shift(2u)))
         & LEAF_SUM_MASK;
}

uint64_t moved_leaf(uint slot) {
    return uint64_t(VOXGI_LEAF_MOVED) | (uint64_t(slot) << VOXGI_LEAF_COUNT_BITS);
}

uint crowded_slot(uint64_t moved) {
    return uint(moved >> VOXGI_LEAF_COUNT_BITS);
}

// The words of a crowded slot, from its first.
#define CROWDED_COUNT_RED 0u
#define CROWDED_GREEN_BLUE 1u
#define CROWDED_NORMAL 2u
#define CROWDED_EMISSION 4u

#endif
