#version 450
// Clears the nodes of level `push.level`, just allocated, and at the leaf level their
// accumulators.
#include "octree_common.glsl"
layout(local_size_x = VOXGI_OCTREE_LOCAL_SIZE) in;

void main() {
    OctreeLevel level = state.levels[push.level];
    if (gl_GlobalInvocationID.x >= level.node_count) {
        return;
    }
    uint node = level.first_node + gl_GlobalInvocationID.x;
    push.nodes.at[node] = 0u;
    if (push.level < push.leaf_level) {
        // The leaf resolve writes every leaf's value and opacity; the mip only occupied nodes'.
        push.node_values.at[node] = uvec4(0u);
        push.node_opacity.at[node] = uvec2(0u);
    }
    uint leaf = gl_GlobalInvocationID.x;
    if (push.level == push.leaf_level && leaf < push.leaf_capacity) {
        for (uint i = 0u; i < VOXGI_LEAF_COUNT_ALBEDO_WORDS; ++i) {
            push.leaf_count_albedo.at[leaf * VOXGI_LEAF_COUNT_ALBEDO_WORDS + i] = 0u;
        }
        for (uint i = 0u; i < VOXGI_LEAF_SUM_WORDS; ++i) {
            push.leaf_normal.at[leaf * VOXGI_LEAF_SUM_WORDS + i] = 0u;
            if (push.emission != 0u) {
                push.leaf_emission.at[leaf * VOXGI_LEAF_SUM_WORDS + i] = 0u;
            }
        }
    }
}
