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
    uint first_child = 1u + 8u * tile;
    push.nodes.at[node] = first_child;
    uvec3 cell = unpack_cell(push.node_cells.at[node]);
    for (uint octant = 0u; octant < 8u; ++octant) {
        push.node_cells.at[first_child + octant] = pack_cell(cell * 2u + octant_offset(octant));
    }
}
