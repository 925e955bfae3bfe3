#version 450
// Resets the build state from the voxelizer's fragment count: the root alone at level 0.
#include "octree_common.glsl"
layout(local_size_x = 1) in;

void main() {
    uint fragments = min(voxelize_stats.fragment_count, push.fragment_capacity);
    state.tile_count = 0u;
    state.crowded_leaves = 0u;
    state.fragment_count = fragments;
    state.fragment_dispatch = groups_for(fragments);
    state.crowded_dispatch = DispatchArgs(0u, 1u, 1u, 0u);
    for (uint level = 0u; level < VOXGI_OCTREE_MAX_LEVELS; ++level) {
        state.levels[level] = OctreeLevel(0u, 0u, 0u, 0u);
        state.level_dispatch[level] = DispatchArgs(0u, 1u, 1u, 0u);
    }
    state.levels[0] = OctreeLevel(0u, 1u, 0u, 0u);
    state.level_dispatch[0] = groups_for(1u);
    push.nodes.at[0] = 0u;
    store_node_values(0u, uvec4(0u));
    store_node_opacity(0u, 0u);
    if (node_index_level() == 0u) {
        push.node_index.at[0] = 0u;  // grids of 1 or 2 voxels a side: the index lists the root
    }
}
