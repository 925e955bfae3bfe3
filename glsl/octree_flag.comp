#version 450
// Marks each node of level `push.level` that holds a fragment for subdivision: one lookup in the
// level's occupancy bitmap per node, so a level costs its nodes, not the fragments.
#include "octree_common.glsl"
layout(local_size_x = VOXGI_OCTREE_LOCAL_SIZE) in;

void main() {
    OctreeLevel level = state.levels[push.level];
    if (gl_GlobalInvocationID.x >= level.node_count) {
        return;
    }
    uint node = level.first_node + gl_GlobalInvocationID.x;
    uint index = morton(node_cell(push.node_cells, node));
    if ((push.occupancy.at[occupancy_word(push.level, index)] & (1u << (index % 32u))) != 0u) {
        // A new node has no children yet: this invocation alone writes its word.
        push.nodes.at[node] = VOXGI_NODE_FLAG;
    }
}
