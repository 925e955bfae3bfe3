#version 450
// Each flagged node of level `push.level` reserves a tile of 8 children. Requests beyond the
// node pool's capacity are still counted, so the host learns the size it needs.
#include "octree_common.glsl"
layout(local_size_x = VOXGI_OCTREE_LOCAL_SIZE) in;

void main() {
    OctreeLevel level = state.levels[push.level];
    if (gl_GlobalInvocationID.x >= level.node_count) {
        return;
    }
    uint node = level.first_node + gl_GlobalInvocationID.x;
    if ((push.nodes.at[node] & VOXGI_NODE_FLAG) == 0u) {
        return;
    }
    uint tile = atomicAdd(state.tile_count, 1u);
    if (tile >= push.tile_capacity) {
        push.nodes.at[node] = 0u;
        return;
    }
    push.nodes.at[node] = 1u + 8u * tile;
    push.node_cells.at[tile] = pack_cell(node_cell(push.node_cells, node));
}
