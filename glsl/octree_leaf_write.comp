#version 450
// Each fragment adds its attributes to its leaf: a compare-and-swap loop claims a slot in the
// leaf's count (saturating, bounded) and adds the red sum with it, and only a claimed
// contribution adds the other sums. Two 32-bit fields share a 64-bit word, one atomic each.
// Only the attributes push.attributes names are added (the GI frame keeps none but emission).
// Reads the fragments, the node index and the child words as texels (see octree_common.glsl).
#define VOXGI_OCTREE_TEXEL_SET 1
#include "octree_common.glsl"
layout(local_size_x = VOXGI_OCTREE_LOCAL_SIZE) in;

bool claim_contribution(uint word, uint red) {
    // The first guess through the texel view (llvmpipe loads it without the loop over
    // the lanes): a stale guess only costs the compare-and-swap one more attempt.
    uint64_t expected = packUint2x32(imageLoad(leaf_count_albedo_texels, int(word)).xy);
    for (uint attempt = 0u; attempt < VOXGI_MAX_CAS_ATTEMPTS; ++attempt) {
        if (unpackUint2x32(expected).x >= VOXGI_COUNT_LIMIT) {
            atomicAdd(voxelize_stats.count_saturated, 1u);
            return false;
        }
        uint64_t seen = atomicCompSwap(push.leaf_count_albedo.at[word], expected, expected + packUint2x32(uvec2(1u, red)));
        if (seen == expected) {
            return true;
        }
        expected = seen;
    }
    atomicAdd(voxelize_stats.cas_exhausted, 1u);
    return false;
}

uint channel(uint packed, uint c) {
    return (packed >> (8u * c)) & 0xffu;
}

// Adds an RGB value to a leaf accumulator: red and green in its first word, blue in its second.
void add_rgb(Uint64Array sums, uint word, uint packed) {
    atomicAdd(sums.at[word], packUint2x32(uvec2(channel(packed, 0u), channel(packed, 1u))));
    atomicAdd(sums.at[word + 1u], uint64_t(channel(packed, 2u)));
}

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= state.fragment_count) {
        return;
    }
    uvec4 record = imageLoad(fragment_texels, int(i));
    VoxelFragment fragment = VoxelFragment(record.x, record.y, record.z, record.w);
    uint node = find_indexed_cell(fragment_voxel(fragment.position), push.leaf_level);
    if (node == INVALID_NODE) {
        return;
    }
    uint leaf = node - state.levels[push.leaf_level].first_node;
    uint word = leaf * VOXGI_LEAF_ACCUMULATOR_WORDS;
    bool albedo = accumulates(VOXGI_ATTRIBUTE_ALBEDO);
    uint red = albedo ? channel(fragment.albedo, 0u) : 0u;
    if (leaf >= push.leaf_capacity || !claim_contribution(word, red)) {
        return;  // beyond the accumulators: the host sees the leaf count and grows them
    }
    if (albedo) {
        atomicAdd(push.leaf_count_albedo.at[word + 1u], packUint2x32(uvec2(channel(fragment.albedo, 1u), channel(fragment.albedo, 2u))));
    }
    if (accumulates(VOXGI_ATTRIBUTE_NORMAL)) {
        add_rgb(push.leaf_normal, word, fragment.normal);
    }
    if (accumulates(VOXGI_ATTRIBUTE_EMISSION)) {
        add_rgb(push.leaf_emission, word, fragment.emission);
    }
}
