// A leaf accumulator word (see LEAF_COUNT_BITS in src/gpu_constants.rs): the count of claimed
// fragments in its low VOXGI_LEAF_COUNT_BITS bits (in the count-and-albedo word; 0 in the
// others), then the red, green and blue sums of 8-bit quantized values, VOXGI_LEAF_SUM_BITS
// bits each. Below the count limit no field carries into the next, so one 64-bit add adds them
// all. A count-and-albedo word whose count field reads VOXGI_LEAF_MOVED holds the index of the
// leaf's crowded slot above it instead: VOXGI_CROWDED_LEAF_WORDS words of 32-bit field pairs.
// Included after octree_common.glsl (its push constants, statistics and int64 types).
#ifndef VOXGI_LEAF_ACCUMULATOR
#define VOXGI_LEAF_ACCUMULATOR

const uint LEAF_COUNT_MASK = (1u << VOXGI_LEAF_COUNT_BITS) - 1u;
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
    return uint(word) & LEAF_COUNT_MASK;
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

// What claim_count found.
const uint CLAIMED = 0u;
const uint CLAIM_FULL = 1u;       // the count had reached `limit`: nothing added
const uint CLAIM_EXHAUSTED = 2u;  // every attempt lost to another: nothing added, counted

// Adds `contribution` (a count of 1 and sums) to word `index` of `words` by a compare-and-swap
// loop bounded by VOXGI_MAX_CAS_ATTEMPTS, unless the count in the word's bits `count_mask`
// has reached `limit`. `expected` is the first guess at the word: a stale one only costs an
// attempt. Both layouts claim through it: a leaf's packed word and a crowded slot's first.
uint claim_count(Uint64Array words, uint index, uint64_t expected, uint64_t contribution, uint count_mask,
                 uint limit) {
    for (uint attempt = 0u; attempt < VOXGI_MAX_CAS_ATTEMPTS; ++attempt) {
        if ((uint(expected) & count_mask) >= limit) {
            return CLAIM_FULL;
        }
        uint64_t seen = atomicCompSwap(words.at[index], expected, expected + contribution);
        if (seen == expected) {
            return CLAIMED;
        }
        expected = seen;
    }
    atomicAdd(voxelize_stats.cas_exhausted, 1u);
    return CLAIM_EXHAUSTED;
}

// Crowded slots for the fragment list's capacity; twin of `crowded_capacity` in
// src/passes/octree.rs.
uint crowded_capacity() {
    return push.fragment_capacity / VOXGI_LEAF_COUNT_LIMIT;
}

// The words of a crowded slot, from its first: the count with the red albedo sum, green with
// blue, and for normal and emission red with green, then blue.
#define CROWDED_COUNT_RED 0u
#define CROWDED_GREEN_BLUE 1u
#define CROWDED_NORMAL 2u
#define CROWDED_EMISSION 4u

// Adds an RGB value to a crowded slot's pair of words (CROWDED_NORMAL or CROWDED_EMISSION).
void add_crowded_rgb(uint word, uvec3 rgb) {
    atomicAdd(push.leaf_crowded.at[word], packUint2x32(rgb.rg));
    atomicAdd(push.leaf_crowded.at[word + 1u], uint64_t(rgb.b));
}

// The sums add_crowded_rgb added at `word`.
vec3 crowded_rgb(uint word) {
    return vec3(unpackUint2x32(push.leaf_crowded.at[word]), unpackUint2x32(push.leaf_crowded.at[word + 1u]).x);
}

#endif
