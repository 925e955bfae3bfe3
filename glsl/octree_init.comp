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
    nodes[node] = 0u;
    node_values[node] = uvec4(0u);
    node_opacity[node] = uvec2(0u);
    uint leaf = gl_GlobalInvocationID.x;
    if (push.level == push.leaf_level && leaf < push.leaf_capacity) {
        for (uint i = 0u; i < VOXGI_LEAF_COUNT_ALBEDO_WORDS; ++i) {
            leaf_count_albedo[leaf * VOXGI_LEAF_COUNT_ALBEDO_WORDS + i] = 0u;
        }
        for (uint i = 0u; i < VOXGI_LEAF_SUM_WORDS; ++i) {
            leaf_normal[leaf * VOXGI_LEAF_SUM_WORDS + i] = 0u;
            leaf_emission[leaf * VOXGI_LEAF_SUM_WORDS + i] = 0u;
        }
    }
}
