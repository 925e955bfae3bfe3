#version 450
// Each fragment adds its attributes to its leaf: a compare-and-swap loop claims a slot in the
// leaf's count (saturating, bounded), and only a claimed contribution adds to the sums.
#include "octree_common.glsl"
layout(local_size_x = VOXGI_OCTREE_LOCAL_SIZE) in;

bool claim_contribution(uint word) {
    uint expected = push.leaf_count_albedo.at[word];
    for (uint attempt = 0u; attempt < VOXGI_MAX_CAS_ATTEMPTS; ++attempt) {
        if (expected >= VOXGI_COUNT_LIMIT) {
            atomicAdd(voxelize_stats.count_saturated, 1u);
            return false;
        }
        uint seen = atomicCompSwap(push.leaf_count_albedo.at[word], expected, expected + 1u);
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

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= state.fragment_count) {
        return;
    }
    VoxelFragment fragment = push.fragments.at[i];
    uint node = find_cell(fragment_voxel(fragment.position), push.leaf_level);
    if (node == INVALID_NODE) {
        return;
    }
    uint leaf = node - state.levels[push.leaf_level].first_node;
    if (leaf >= push.leaf_capacity || !claim_contribution(leaf * VOXGI_LEAF_COUNT_ALBEDO_WORDS)) {
        return;  // beyond the accumulators: the host sees the leaf count and grows them
    }
    for (uint c = 0u; c < 3u; ++c) {
        atomicAdd(push.leaf_count_albedo.at[leaf * VOXGI_LEAF_COUNT_ALBEDO_WORDS + 1u + c], channel(fragment.albedo, c));
        atomicAdd(push.leaf_normal.at[leaf * VOXGI_LEAF_SUM_WORDS + c], channel(fragment.normal, c));
        if (push.emission != 0u) {
            atomicAdd(push.leaf_emission.at[leaf * VOXGI_LEAF_SUM_WORDS + c], channel(fragment.emission, c));
        }
    }
}
