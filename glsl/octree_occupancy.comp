#version 450
// Each fragment marks the cell one level above the leaves that holds it, in that level's
// occupancy bitmap: the one pass over the fragments that the flagging of every level needs.
// Reads the fragments as texels (see octree_common.glsl).
#define VOXGI_OCTREE_TEXEL_SET 1
#include "octree_common.glsl"
layout(local_size_x = VOXGI_OCTREE_LOCAL_SIZE) in;

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= state.fragment_count) {
        return;
    }
    uint level = push.leaf_level - 1u;
    uint index = morton(fragment_voxel(imageLoad(fragment_texels, int(i)).x) >> 1u);
    uint word = occupancy_word(level, index);
    uint bit = 1u << (index % 32u);
    // Neighbouring fragments mostly share a word already set: reading first spares the atomic.
    if ((push.occupancy.at[word] & bit) == 0u) {
        atomicOr(push.occupancy.at[word], bit);
    }
}
