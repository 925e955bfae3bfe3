#version 450
// Clears the nodes of level `push.level` (above the leaves), just allocated, and lists them in the
// node index on its level. The leaf resolve writes every leaf, and the leaf accumulators are
// cleared by a fill.
#include "octree_common.glsl"
layout(local_size_x = VOXGI_OCTREE_LOCAL_SIZE) in;

void main() {
    OctreeLevel level = state.levels[push.level];
    if (gl_GlobalInvocationID.x >= level.node_count) {
        return;
    }
    uint node = level.first_node + gl_GlobalInvocationID.x;
    push.nodes.at[node] = 0u;
    store_node_values(node, uvec4(0u));
    store_node_opacity(node, 0u);
    if (push.level == node_index_level()) {
        push.node_index.at[morton(node_cell(push.node_cells, node))] = node;
    }
}
