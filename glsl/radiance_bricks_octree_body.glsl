// The radiance brick fill (radiance_bricks_octree.comp; radiance_bricks_octree_packed.comp for
// packed bricks, RenderSettings::packed_radiance, which store the colour alone). Fills face
// `BRICK_FACE` of the radiance bricks of every node of level `push.level` (above the
// leaves), laid out like the albedo bricks (octree_bricks.comp) with the faces side by side
// along x: each of the 27 samples at the node's corners, edge and face midpoints and centre is
// the value of a cell of this level centred there, filtered (filter_children) from the 8 cells
// of the level below that meet there (outside the grid, the nearest inside it along every axis
// but the face's: CLAMP_BLOCK_TO_GRID), so neighbouring bricks agree on shared faces (and the dense
// lattice, dense_lattice.glsl, holds the same values).
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_control_flow_attributes : require
#include "radiance_octree.glsl"
#include "octree_neighbours.glsl"

// How many faces the storage keeps (6 anisotropic, 7 with the lobe, 1 isotropic) and the one this pipeline
// fills: constants, so that with the loops unrolled every index into the 4^3 block and into a
// sample's 8 children is a constant and both stay in registers. llvmpipe keeps an array indexed
// at run time in memory, and one invocation filling all six faces (a runtime face in a loop) took
// this pass 2.6-3.0 s at Sponza 256^3.
layout(constant_id = 0) const uint BRICK_FACES = 6u;
layout(constant_id = 1) const uint BRICK_FACE = 0u;
// Whether the level below is the leaves (this is the level above them, most of the nodes): a
// constant, so that each of the 64 cells is one fetch, where a run-time leaf test made
// llvmpipe fetch both the leaf and the interior texel.
layout(constant_id = 2) const bool BRICK_FROM_LEAVES = false;

void main() {
    uint node = level_node(push.level);
    if (node == INVALID_NODE) {
        return;
    }
    // The 4^3 cells of the level below around this node (see octree_neighbours.glsl), each
    // fetched once.
    find_neighbour_children(node, node_cell(push.node_cells, node));
    uint first_leaf = state.levels[push.leaf_level].first_node;
    vec4 value_of[64];
    [[unroll]] for (int i = 0; i < 64; ++i) {
        uint around = block_node(i);
        value_of[i] = around == INVALID_NODE ? vec4(0.0)
                      : (BRICK_FROM_LEAVES ? leaf_radiance_of(around, first_leaf) : interior_radiance_of(around, BRICK_FACE));
        if (BRICK_FROM_LEAVES && BRICK_FACE == VOXGI_LOBE_FACE && around != INVALID_NODE) {
            value_of[i] = leaf_lobe_value(around, first_leaf, value_of[i]);  // lobed radiance
        }
    }
    CLAMP_BLOCK_TO_GRID(value_of, filtered_axis(BRICK_FACE, BRICK_FACES), .xyzw)
    ivec3 origin = brick_origin(node) + ivec3(int(BRICK_FACE * VOXGI_BRICK_POOL_WIDTH * VOXGI_BRICK_SIZE), 0, 0);
    [[unroll]] for (int i = 0; i < 27; ++i) {
        ivec3 sample_offset = ivec3(i % 3, (i / 3) % 3, i / 9);
        vec4 children[8];
        [[unroll]] for (int j = 0; j < 8; ++j) {
            ivec3 c = sample_offset + ivec3(j & 1, (j >> 1) & 1, j >> 2);
            children[j] = value_of[c.x | (c.y << 2) | (c.z << 4)];
        }
        vec4 value = filter_children(children, BRICK_FACE, BRICK_FACES);
#ifdef VOXGI_PACKED_RADIANCE_BRICKS
        // The cones take this sample's opacity from the opacity brick (8 bits, filtered up the
        // levels from 8-bit values), so the colour is premultiplied by that opacity instead of
        // its own: colour and opacity then vanish together, where a colour whose 8-bit opacity
        // is 0 would be divided by another face's opacity when the faces are combined.
        float stored_opacity = imageLoad(opacity_bricks, brick_origin(node) + sample_offset)[BRICK_FACE / 2u];
        value.rgb = value.a > 0.0 ? value.rgb * (stored_opacity / value.a) : vec3(0.0);
#endif
        imageStore(radiance_bricks, origin + sample_offset, value);
    }
}
