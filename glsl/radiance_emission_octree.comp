#version 450
// Adds each occupied leaf's emitted radiance (its fragments' mean emission).
#extension GL_GOOGLE_include_directive : require
#include "radiance_octree.glsl"

void main() {
    uint node = level_node(push.leaf_level);
    if (node != INVALID_NODE && node_occupied(node)) {
        uint slot = leaf_slot(node);
        push.leaf_radiance.at[slot].rgb += unpackUnorm4x8(push.leaf_emitted.at[slot]).rgb * (push.emission_scale * push.radiance_scale);
    }
}
