#version 450
// Filters the radiance of level `push.level` from its children (the level below is done), for
// every face (see filter_children): premultiplied by opacity, so empty space does not darken it.
#extension GL_GOOGLE_include_directive : require
#include "radiance_octree.glsl"
#extension GL_EXT_control_flow_attributes : require

// The storage's faces (6 anisotropic, 7 with the lobe, 1 isotropic): a constant, so that the face loop unrolls
// and the filter indexes its 8 children with constants (indexed at run time, llvmpipe keeps
// the array in memory: Sponza's mips at 256^3 took 104-121 against 22 ms so).
layout(constant_id = 0) const uint MIP_FACES = 6u;
// Whether the children are leaves (this is the level above them, most of the nodes): a
// constant, so that their isotropic values are fetched once for all faces, and from the leaves
// alone (llvmpipe runs both sides of a branch: a run-time test fetched them for every face,
// from both the leaf and the interior arrays).
layout(constant_id = 1) const bool MIP_FROM_LEAVES = false;

void main() {
    uint node = level_node(push.level);
    if (node == INVALID_NODE) {
        return;
    }
    uint first_child = child_word(node) & ~VOXGI_NODE_FLAG;
    // Leaves are isotropic: above them every face filters the same 8 values, fetched once.
    uint first_leaf = state.levels[push.leaf_level].first_node;
    vec4 children[8];
    [[unroll]] for (uint face = 0u; face < MIP_FACES; ++face) {
        if (face == 0u || !MIP_FROM_LEAVES) {
            for (uint c = 0u; c < 8u; ++c) {
                uint child = first_child + c;
                children[c] = first_child == 0u ? vec4(0.0)
                              : (MIP_FROM_LEAVES ? leaf_radiance_of(child, first_leaf) : interior_radiance_of(child, face));
            }
        }
        vec4 filtered[8] = children;
        if (MIP_FROM_LEAVES && face == VOXGI_LOBE_FACE) {
            // Lobed radiance (MIP_FACES is VOXGI_LOBED_FACES): the leaves' lobes.
            for (uint c = 0u; c < 8u; ++c) {
                filtered[c] = first_child == 0u ? vec4(0.0) : leaf_lobe_value(first_child + c, first_leaf, children[c]);
            }
        }
        push.interior_radiance.at[node * MIP_FACES + face] = filter_children(filtered, face, MIP_FACES);
    }
}
