#version 450
// Filters the radiance of level `push.level` from its children (the level below is done), for
// every face (see filter_children): premultiplied by opacity, so empty space does not darken it.
#extension GL_GOOGLE_include_directive : require
#include "radiance_octree.glsl"

void main() {
    uint node = level_node(push.level);
    if (node == INVALID_NODE) {
        return;
    }
    uint first_child = child_word(node) & ~VOXGI_NODE_FLAG;
    // Leaves are isotropic: above them every face filters the same 8 values, fetched once.
    bool children_are_leaves = push.level + 1u == push.leaf_level;
    uint first_leaf = state.levels[push.leaf_level].first_node;
    vec4 children[8];
    for (uint face = 0u; face < push.faces; ++face) {
        if (face == 0u || !children_are_leaves) {
            for (uint c = 0u; c < 8u; ++c) {
                children[c] = first_child == 0u ? vec4(0.0) : radiance_of(first_child + c, face, first_leaf);
            }
        }
        push.interior_radiance.at[node * push.faces + face] = filter_children(children, face, push.faces);
    }
}
