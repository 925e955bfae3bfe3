#version 450
// Fills the radiance bricks of every node of level `push.level` (above the leaves), laid out
// like the albedo bricks (octree_bricks.comp) with the faces side by side along x: for each
// face, each of the 27 samples at the node's corners, edge and face midpoints and centre is the
// value of a cell of this level centred there, filtered (filter_children) from the 8 cells of
// the level below that meet there, so neighbouring bricks agree on shared faces (and the dense
// lattice, dense_lattice.glsl, holds the same values).
#extension GL_GOOGLE_include_directive : require
#include "radiance_octree.glsl"

void main() {
    uint node = level_node(push.level);
    if (node == INVALID_NODE) {
        return;
    }
    ivec3 cell = ivec3(node_cell(push.node_cells, node));
    uint first_child = push.nodes.at[node] & ~VOXGI_NODE_FLAG;
    uint below = push.level + 1u;
    // The 4^3 cells of the level below around this node: its own 8 children and a ring of
    // its neighbours' children, each looked up once.
    uint around[64];
    for (int i = 0; i < 64; ++i) {
        ivec3 offset = ivec3(i & 3, (i >> 2) & 3, i >> 4);
        ivec3 child = offset - 1;
        ivec3 c = cell * 2 - 1 + offset;
        if (all(greaterThanEqual(child, ivec3(0))) && all(lessThanEqual(child, ivec3(1)))) {
            around[i] = first_child == 0u ? INVALID_NODE : first_child + uint(child.x | (child.y << 1) | (child.z << 2));
        } else if (any(lessThan(c, ivec3(0))) || any(greaterThanEqual(c, ivec3(1 << below)))) {
            around[i] = INVALID_NODE;
        } else {
            around[i] = find_cell(uvec3(c), below);
        }
    }
    ivec3 origin = brick_origin(node);
    int face_width = int(VOXGI_BRICK_POOL_WIDTH * VOXGI_BRICK_SIZE);
    for (uint face = 0u; face < push.faces; ++face) {
        for (int i = 0; i < 27; ++i) {
            ivec3 sample_offset = ivec3(i % 3, (i / 3) % 3, i / 9);
            vec4 children[8];
            for (int j = 0; j < 8; ++j) {
                ivec3 c = sample_offset + ivec3(j & 1, (j >> 1) & 1, j >> 2);
                uint n = around[c.x | (c.y << 2) | (c.z << 4)];
                children[j] = n == INVALID_NODE ? vec4(0.0) : radiance_of(n, face);
            }
            ivec3 texel = origin + sample_offset + ivec3(int(face) * face_width, 0, 0);
            imageStore(radiance_bricks, texel, filter_children(children, face, push.faces));
        }
    }
}
