#version 450
// The occupancy bitmap of level `push.level` from the level below: a cell holds a fragment when
// any of its 8 children does, and in Morton order those are one byte of the finer bitmap. One
// invocation per word.
#include "octree_common.glsl"
layout(local_size_x = VOXGI_OCTREE_LOCAL_SIZE) in;

void main() {
    uint w = gl_GlobalInvocationID.x;
    if (w >= occupancy_words(push.level)) {
        return;
    }
    uint cells = 1u << (3u * push.level);
    uint first_fine = occupancy_word(push.level + 1u, 0u);
    uint word = 0u;
    for (uint b = 0u; b < 32u && 32u * w + b < cells; ++b) {
        uint index = 32u * w + b;  // the cell's children are fine bits 8 index .. 8 index + 7
        uint fine = push.occupancy.at[first_fine + index / 4u];
        if (((fine >> (8u * (index % 4u))) & 0xffu) != 0u) {
            word |= 1u << b;
        }
    }
    push.occupancy.at[occupancy_word(push.level, 0u) + w] = word;
}
