#version 450
// Marks each node of level `push.level` that holds a fragment for subdivision: one lookup in the
// level's occupancy bitmap per node, so a level costs its nodes, not the fragments. Each
// workgroup also counts the nodes it flagged, from which octree_tile_offsets.comp gives it its
// first tile.
#define VOXGI_OCTREE_GROUP_TILES 1
#include "octree_common.glsl"
layout(local_size_x = VOXGI_OCTREE_LOCAL_SIZE) in;

shared uint flagged_in_group;

void main() {
    if (gl_LocalInvocationIndex == 0u) {
        flagged_in_group = 0u;
    }
    barrier();
    OctreeLevel level = state.levels[push.level];
    if (gl_GlobalInvocationID.x < level.node_count) {
        uint node = level.first_node + gl_GlobalInvocationID.x;
        uint index = morton(node_cell(push.node_cells, node));
        if ((push.occupancy.at[occupancy_word(push.level, index)] & (1u << (index % 32u))) != 0u) {
            // A new node has no children yet: this invocation alone writes its word.
            push.nodes.at[node] = VOXGI_NODE_FLAG;
            atomicAdd(flagged_in_group, 1u);
        }
    }
    barrier();
    if (gl_LocalInvocationIndex == 0u) {
        group_tiles[gl_WorkGroupID.x] = flagged_in_group;
    }
}
