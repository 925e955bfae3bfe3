// Addressing in the sparse voxel octree, for any pass whose push block `push` holds the child
// words as `UintArray nodes` (see device_arrays.glsl): cells, tiles and bricks. Node 0 is the
// root; every other node lives in a tile of 8 siblings in octant order (x | y << 1 | z << 2);
// an interior node's child word is 0 without children, else the index of its first child
// (VOXGI_NODE_FLAG marks a node the build is subdividing); a leaf's is VOXGI_LEAF_OCCUPIED where
// it holds a fragment, else 0. The build subdivides exactly the occupied cells, so a node's word
// is nonzero exactly when it covers a fragment (node_occupied).
#ifndef VOXGI_OCTREE_NODES
#define VOXGI_OCTREE_NODES

const uint INVALID_NODE = 0xffffffffu;

// Unpacks 10-bit x, y, z (a fragment's voxel, or a node's packed cell).
uvec3 fragment_voxel(uint position) {
    uint mask = (1u << VOXGI_FRAGMENT_POSITION_BITS) - 1u;
    return uvec3(position, position >> VOXGI_FRAGMENT_POSITION_BITS, position >> (2u * VOXGI_FRAGMENT_POSITION_BITS)) & mask;
}

uint pack_cell(uvec3 cell) {
    return cell.x | (cell.y << VOXGI_FRAGMENT_POSITION_BITS) | (cell.z << (2u * VOXGI_FRAGMENT_POSITION_BITS));
}

uvec3 unpack_cell(uint packed) {
    return fragment_voxel(packed);
}

uvec3 octant_offset(uint octant) {
    return uvec3(octant & 1u, (octant >> 1u) & 1u, (octant >> 2u) & 1u);
}

// Node `node`'s child word: loaded from the texel buffer `child_word_texels` in passes that
// declare it and define VOXGI_CHILD_WORD_TEXELS (octree_common.glsl, radiance_octree.glsl),
// else by address.
uint child_word(uint node) {
#ifdef VOXGI_CHILD_WORD_TEXELS
    return imageLoad(child_word_texels, int(node)).x;
#else
    return push.nodes.at[node];
#endif
}

bool node_occupied(uint node) {
    return (child_word(node) & ~VOXGI_NODE_FLAG) != 0u;
}

// The cell of node `node` on its level. A tile's 8 nodes are the children of one parent, so
// `tile_cells` holds the parent's packed cell once per tile (4 bytes per 8 nodes); the root's
// cell is the origin.
uvec3 node_cell(UintArray tile_cells, uint node) {
    if (node == 0u) {
        return uvec3(0u);
    }
    uint tile = (node - 1u) / 8u;
    return unpack_cell(tile_cells.at[tile]) * 2u + octant_offset((node - 1u) % 8u);
}

// The node of cell `cell` on `level`, walked down from `node`, the cell's ancestor on
// `from_level`; INVALID_NODE where the octree has no such node.
uint descend_to_cell(uint node, uint from_level, uvec3 cell, uint level) {
    for (uint l = from_level; l < level && l < VOXGI_OCTREE_MAX_LEVELS; ++l) {
        uint child = child_word(node) & ~VOXGI_NODE_FLAG;
        if (child == 0u) {
            return INVALID_NODE;
        }
        uvec3 bit = (cell >> (level - 1u - l)) & 1u;
        node = child + (bit.x | (bit.y << 1u) | (bit.z << 2u));
    }
    return node;
}

// The node of cell `cell` on `level`, or INVALID_NODE where the octree has no such node.
uint find_cell(uvec3 cell, uint level) {
    return descend_to_cell(0u, 0u, cell, level);
}

// The first texel of node `node`'s 3^3 brick in the brick pool.
ivec3 brick_origin(uint node) {
    uvec3 brick = uvec3(node % VOXGI_BRICK_POOL_WIDTH, (node / VOXGI_BRICK_POOL_WIDTH) % VOXGI_BRICK_POOL_WIDTH,
                        node / (VOXGI_BRICK_POOL_WIDTH * VOXGI_BRICK_POOL_WIDTH));
    return ivec3(brick * VOXGI_BRICK_SIZE);
}

#endif
