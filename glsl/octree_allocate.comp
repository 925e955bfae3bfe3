#version 450
// Each flagged node of level `push.level` reserves a tile of 8 children. Requests beyond the
// node pool's capacity are still counted, so the host learns the size it needs. A subgroup
// reserves its flagged nodes' tiles with one atomic add, each node's tile the count of flagged
// nodes below it in the subgroup (a ballot): the tile counter is the one word every flagged
// node contends for.
#include "octree_common.glsl"
#extension GL_KHR_shader_subgroup_ballot : require
layout(local_size_x = VOXGI_OCTREE_LOCAL_SIZE) in;

void main() {
    OctreeLevel level = state.levels[push.level];
    uint node = level.first_node + gl_GlobalInvocationID.x;
    bool flagged = gl_GlobalInvocationID.x < level.node_count && (push.nodes.at[node] & VOXGI_NODE_FLAG) != 0u;
    // Every invocation of the subgroup takes part in the ballot before any returns.
    uvec4 requests = subgroupBallot(flagged);
    uint first_tile = 0u;
    if (subgroupElect()) {
        first_tile = atomicAdd(state.tile_count, subgroupBallotBitCount(requests));
    }
    first_tile = subgroupBroadcastFirst(first_tile);
    if (!flagged) {
        return;
    }
    uint tile = first_tile + subgroupBallotExclusiveBitCount(requests);
    if (tile >= push.tile_capacity) {
        push.nodes.at[node] = 0u;
        return;
    }
    push.nodes.at[node] = 1u + 8u * tile;
    push.node_cells.at[tile] = pack_cell(node_cell(push.node_cells, node));
}
