#version 450
// Starts the leaves' radiance over: none, with the leaf's opacity (1 where occupied), and their
// lit-side lobes where the storage keeps them.
#extension GL_GOOGLE_include_directive : require
#include "radiance_octree.glsl"

void main() {
    uint node = level_node(push.leaf_level);
    if (node != INVALID_NODE) {
        push.leaf_radiance.at[leaf_slot(node)] = vec4(0.0, 0.0, 0.0, node_occupied(node) ? 1.0 : 0.0);
        if ((push.flags & VOXGI_RADIANCE_LIT_SIDE_LOBES) != 0u) {
            leaf_lobes[leaf_slot(node)] = vec4(0.0);
        }
    }
}
