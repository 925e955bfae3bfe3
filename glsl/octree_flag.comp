#version 450
// Each fragment marks the level-`push.level` node it lies in for subdivision, found one step
// below the node the previous level's pass left for it (O(1) per fragment and level).
#include "octree_common.glsl"
layout(local_size_x = VOXGI_OCTREE_LOCAL_SIZE) in;

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= state.fragment_count) {
        return;
    }
    uint node = step_down(push.fragment_nodes.at[i], fragment_voxel(push.fragments.at[i].position), push.level);
    push.fragment_nodes.at[i] = node;
    // Most fragments find their node already flagged near the root: reading first spares the
    // atomic (and its contention) for all but the first few.
    if (node != INVALID_NODE && (push.nodes.at[node] & VOXGI_NODE_FLAG) == 0u) {
        atomicOr(push.nodes.at[node], VOXGI_NODE_FLAG);
    }
}
