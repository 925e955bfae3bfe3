#version 450
// Each fragment adds its attributes to its leaf: a compare-and-swap loop claims a slot in the
// leaf's packed count (bounded) and adds the albedo sums with it, and only a claimed
// contribution adds the normal and emission sums, one 64-bit add each (see
// leaf_accumulator.glsl). A fragment whose leaf's packed count is full is only marked here,
// for the crowded-leaf pass (octree_leaf_write_crowded.comp): with that pass's atomics in this
// shader, untaken, the leaf write of Sponza 256³ took 58 ms against 42 on lavapipe.
// Only the attributes push.attributes names are added (the GI frame keeps none but emission).
// Reads the fragments, the node index and the child words as texels (see octree_common.glsl).
#define VOXGI_OCTREE_TEXEL_SET 1
#include "octree_common.glsl"
#include "leaf_accumulator.glsl"
layout(local_size_x = VOXGI_OCTREE_LOCAL_SIZE) in;

// Leaves the fragment to the crowded-leaf pass, and has that pass dispatched over the bitmap.
void mark_crowded(uint fragment) {
    atomicOr(push.crowded_fragments.at[fragment / 32u], 1u << (fragment % 32u));
    atomicMax(state.crowded_dispatch.x, groups_for(crowded_words(state.fragment_count)).x);
}

// Claims a contribution to `leaf` with its albedo sums, or marks the fragment crowded.
bool claim_contribution(uint leaf, uint64_t albedo_sums, uint fragment) {
    // The first guess through the texel view: llvmpipe loads it without the loop over the lanes.
    uint64_t expected = packUint2x32(imageLoad(leaf_count_albedo_texels, int(leaf)).xy);
    uint claim = claim_count(push.leaf_count_albedo, leaf, expected, uint64_t(1) + albedo_sums, LEAF_COUNT_MASK,
                             VOXGI_LEAF_COUNT_LIMIT);
    if (claim == CLAIM_FULL) {
        mark_crowded(fragment);
    }
    return claim == CLAIMED;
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
    bool albedo = accumulates(VOXGI_ATTRIBUTE_ALBEDO);
    uint64_t albedo_sums = albedo ? leaf_sums_of(rgb_channels(fragment.albedo)) : uint64_t(0);
    if (leaf >= push.leaf_capacity || !claim_contribution(leaf, albedo_sums, i)) {
        return;  // beyond the accumulators: the host sees the leaf count and grows them
    }
    if (accumulates(VOXGI_ATTRIBUTE_NORMAL)) {
        atomicAdd(push.leaf_normal.at[leaf], leaf_sums_of(rgb_channels(fragment.normal)));
    }
    if (accumulates(VOXGI_ATTRIBUTE_EMISSION)) {
        atomicAdd(push.leaf_emission.at[leaf], leaf_sums_of(rgb_channels(fragment.emission)));
    }
}
