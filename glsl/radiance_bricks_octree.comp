#version 450
// Fills the radiance bricks of every node of level `push.level` (above the leaves), laid out
// like the albedo bricks (octree_bricks.comp) with the faces side by side along x: for each
// face, each of the 27 samples at the node's corners, edge and face midpoints and centre is the
// value of a cell of this level centred there, filtered (filter_children) from the 8 cells of
// the level below that meet there, so neighbouring bricks agree on shared faces (and the dense
// lattice, dense_lattice.glsl, holds the same values).
#extension GL_GOOGLE_include_directive : require
#include "radiance_octree.glsl"
#include "octree_neighbours.glsl"

void main() {
    uint node = level_node(push.level);
    if (node == INVALID_NODE) {
        return;
    }
    // The 4^3 cells of the level below around this node (see octree_neighbours.glsl): found
    // once, and each cell's value fetched once per face. Unlike the geometry brick fill, the
    // loops over the block stay loops: unrolled over vec4 values they made this pass slower on
    // lavapipe (Sponza 256^3: 4.1 s against 2.6-3.0 s) and its pipeline far slower to compile.
    find_neighbour_children(node, node_cell(push.node_cells, node));
    uint around[64];
    for (int i = 0; i < 64; ++i) {
        around[i] = block_node(i);
    }
    ivec3 origin = brick_origin(node);
    int face_width = int(VOXGI_BRICK_POOL_WIDTH * VOXGI_BRICK_SIZE);
    // Leaves are isotropic: where the cells below are leaves (the finest bricks, most of them),
    // every face reads the same 64 values, so they are fetched for the first face only.
    bool cells_are_leaves = push.level + 1u == push.leaf_level;
    vec4 value_of[64];
    for (uint face = 0u; face < push.faces; ++face) {
        if (face == 0u || !cells_are_leaves) {
            for (int i = 0; i < 64; ++i) {
                value_of[i] = around[i] == INVALID_NODE ? vec4(0.0) : radiance_of(around[i], face);
            }
        }
        for (int i = 0; i < 27; ++i) {
            ivec3 sample_offset = ivec3(i % 3, (i / 3) % 3, i / 9);
            vec4 children[8];
            for (int j = 0; j < 8; ++j) {
                ivec3 c = sample_offset + ivec3(j & 1, (j >> 1) & 1, j >> 2);
                children[j] = value_of[c.x | (c.y << 2) | (c.z << 4)];
            }
            ivec3 texel = origin + sample_offset + ivec3(int(face) * face_width, 0, 0);
            imageStore(radiance_bricks, texel, filter_children(children, face, push.faces));
        }
    }
}
