#version 450
// The fragments the leaf write marked, their leaf's packed count full: the first to arrive
// locks the leaf's count-and-albedo word, takes a crowded slot from the counter, moves the
// count and albedo sums there (32-bit fields) and writes the slot's index into the word; every
// marked fragment then claims its contribution in the slot and adds its sums there. Dispatched
// over the bitmap only where the leaf write marked any (no groups otherwise).
#define VOXGI_OCTREE_TEXEL_SET 1
#include "octree_common.glsl"
#include "leaf_accumulator.glsl"
layout(local_size_x = VOXGI_OCTREE_LOCAL_SIZE) in;

// The slot field of a leaf word while its mover holds it.
const uint LOCKED_SLOT = 0xffffffffu;
const uint NO_SLOT = LOCKED_SLOT;

// Moves a full leaf (its word `full`, now locked) to a new slot. Slots cannot run out
// (crowded_capacity: one per VOXGI_LEAF_COUNT_LIMIT fragments the list holds); if they did,
// the leaf would keep the mean of its packed count, its later fragments dropped and counted.
uint move_leaf(uint leaf, uint64_t full) {
    uint slot = atomicAdd(state.crowded_leaves, 1u);
    if (slot >= crowded_capacity()) {
        atomicExchange(push.leaf_count_albedo.at[leaf], full);
        atomicAdd(voxelize_stats.count_saturated, 1u);
        return NO_SLOT;
    }
    uvec3 albedo = leaf_sums(full);
    uint word = slot * VOXGI_CROWDED_LEAF_WORDS;
    atomicAdd(push.leaf_crowded.at[word + CROWDED_COUNT_RED], packUint2x32(uvec2(leaf_count(full), albedo.r)));
    atomicAdd(push.leaf_crowded.at[word + CROWDED_GREEN_BLUE], packUint2x32(albedo.gb));
    atomicExchange(push.leaf_count_albedo.at[leaf], moved_leaf(slot));
    return slot;
}

// The crowded slot of a leaf whose packed count is full, moving the leaf there first if no
// fragment has yet.
uint crowded_slot_of(uint leaf) {
    for (uint attempt = 0u; attempt < VOXGI_MAX_CAS_ATTEMPTS; ++attempt) {
        uint64_t word = push.leaf_count_albedo.at[leaf];
        if (leaf_count(word) == VOXGI_LEAF_MOVED) {
            uint slot = crowded_slot(word);
            if (slot != LOCKED_SLOT) {
                return slot;
            }
            continue;  // its mover is filling the slot
        }
        if (atomicCompSwap(push.leaf_count_albedo.at[leaf], word, moved_leaf(LOCKED_SLOT)) == word) {
            return move_leaf(leaf, word);
        }
    }
    atomicAdd(voxelize_stats.cas_exhausted, 1u);
    return NO_SLOT;
}

// Claims a contribution in a crowded slot and adds its albedo (nothing at the slot's limit,
// counted).
bool claim_crowded(uint word, uvec3 albedo) {
    uint claim = claim_count(push.leaf_crowded, word + CROWDED_COUNT_RED, push.leaf_crowded.at[word + CROWDED_COUNT_RED],
                             packUint2x32(uvec2(1u, albedo.r)), 0xffffffffu, VOXGI_COUNT_LIMIT);
    if (claim == CLAIM_FULL) {
        atomicAdd(voxelize_stats.count_saturated, 1u);
    }
    if (claim != CLAIMED) {
        return false;
    }
    atomicAdd(push.leaf_crowded.at[word + CROWDED_GREEN_BLUE], packUint2x32(albedo.gb));
    return true;
}

// Adds fragment `i` to its crowded leaf's slot.
void add_crowded(uint i) {
    uvec4 record = imageLoad(fragment_texels, int(i));
    VoxelFragment fragment = VoxelFragment(record.x, record.y, record.z, record.w);
    uint leaf = find_indexed_cell(fragment_voxel(fragment.position), push.leaf_level) - state.levels[push.leaf_level].first_node;
    uint slot = crowded_slot_of(leaf);
    if (slot == NO_SLOT) {
        return;
    }
    uint word = slot * VOXGI_CROWDED_LEAF_WORDS;
    uvec3 albedo = accumulates(VOXGI_ATTRIBUTE_ALBEDO) ? rgb_channels(fragment.albedo) : uvec3(0u);
    if (!claim_crowded(word, albedo)) {
        return;
    }
    if (accumulates(VOXGI_ATTRIBUTE_NORMAL)) {
        add_crowded_rgb(word + CROWDED_NORMAL, rgb_channels(fragment.normal));
    }
    if (accumulates(VOXGI_ATTRIBUTE_EMISSION)) {
        add_crowded_rgb(word + CROWDED_EMISSION, rgb_channels(fragment.emission));
    }
}

// One invocation per bitmap word, taking its marked fragments in turn: a sweep over every
// fragment cost as much as the leaf write's claims on lavapipe, however few were marked.
void main() {
    uint w = gl_GlobalInvocationID.x;
    if (w >= crowded_words(state.fragment_count)) {
        return;
    }
    for (uint marked = push.crowded_fragments.at[w]; marked != 0u; marked &= marked - 1u) {
        add_crowded(32u * w + findLSB(marked));
    }
}
