#version 450
// Each flagged node of level `push.level` takes a tile of 8 children: its workgroup's first tile
// (octree_tile_offsets.comp) plus the flagged nodes before it in the workgroup. Tiles thus follow
// the nodes' order, whatever order the workgroups run in, so the same scene always builds the
// same node array: the root's children are in octant order, so every level lies in Morton
// order of its cells. Requests beyond the node pool's capacity are still counted (by the tile
// offsets), so the host learns the size it needs.
#define VOXGI_OCTREE_GROUP_TILES 1
#include "octree_common.glsl"
layout(local_size_x = VOXGI_OCTREE_LOCAL_SIZE) in;

// One bit per invocation of the workgroup, set where its node is flagged.
shared uint flagged_bits[VOXGI_OCTREE_LOCAL_SIZE / 32];

void main() {
    uint lane = gl_LocalInvocationIndex;
    if (lane < VOXGI_OCTREE_LOCAL_SIZE / 32) {
        flagged_bits[lane] = 0u;
    }
    barrier();
    OctreeLevel level = state.levels[push.level];
    uint node = level.first_node + gl_GlobalInvocationID.x;
    bool flagged = gl_GlobalInvocationID.x < level.node_count && (push.nodes.at[node] & VOXGI_NODE_FLAG) != 0u;
    if (flagged) {
        atomicOr(flagged_bits[lane / 32u], 1u << (lane % 32u));
    }
    barrier();
    if (!flagged) {
        return;
    }
    uint before = bitCount(flagged_bits[lane / 32u] & ((1u << (lane % 32u)) - 1u));
    for (uint word = 0u; word < lane / 32u; ++word) {
        before += bitCount(flagged_bits[word]);
    }
    uint tile = group_tiles[gl_WorkGroupID.x] + before;
    if (tile >= push.tile_capacity) {
        push.nodes.at[node] = 0u;
        return;
    }
    push.nodes.at[node] = 1u + 8u * tile;
    push.node_cells.at[tile] = pack_cell(node_cell(push.node_cells, node));
}
