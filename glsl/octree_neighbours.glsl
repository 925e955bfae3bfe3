// The 4^3 cells of level push.level + 1 around a node of level push.level: the children of the
// node and of its 26 same-level neighbours, which the brick passes (octree_bricks.comp,
// radiance_bricks_octree.comp) filter into the node's 27 brick samples. For passes whose push
// block holds `level` and the child words as `UintArray nodes`, after octree_nodes.glsl.
//
// Each neighbour is walked from the ancestor it shares with the node (one or two steps for most
// instead of push.level), then each cell is one child word away. The loops here are unrolled so
// that every index into these arrays is a constant and the arrays stay in registers (indexed
// per invocation, llvmpipe keeps them in memory).
#ifndef VOXGI_OCTREE_NEIGHBOURS
#define VOXGI_OCTREE_NEIGHBOURS
#extension GL_EXT_control_flow_attributes : require

// The nodes on the path from the root to the node: path[l] is its ancestor on level l (and the
// node itself from push.level on).
uint path[VOXGI_OCTREE_MAX_LEVELS];

// The first child of the node and of each neighbour, (x, y, z) offsets -1..1 at index
// (x + 1) + 3 (y + 1) + 9 (z + 1); 0 where the cell is missing or has no children.
uint first_children[27];

// Which outer layers of the 4^3 block lie outside the grid: layer 0 along axis a where the node
// is on the grid's low face (block_outside_low[a]), layer 3 on its high face.
bvec3 block_outside_low;
bvec3 block_outside_high;

void find_path(uvec3 cell) {
    uint at = 0u;
    [[unroll]] for (uint l = 0u; l < VOXGI_OCTREE_MAX_LEVELS; ++l) {
        if (l > 0u && l <= push.level) {
            uvec3 bit = (cell >> (push.level - l)) & 1u;
            at = (child_word(at) & ~VOXGI_NODE_FLAG) + (bit.x | (bit.y << 1u) | (bit.z << 2u));
        }
        path[l] = at;
    }
}

// The node of cell `neighbour` of push.level next to the node at `cell`, or INVALID_NODE where
// the octree has no such cell. The two cells share their ancestors down to the level above the
// highest coordinate bit in which they differ, so the walk starts there.
uint neighbour_node(ivec3 neighbour, uvec3 cell) {
    if (any(lessThan(neighbour, ivec3(0))) || any(greaterThanEqual(neighbour, ivec3(1 << push.level)))) {
        return INVALID_NODE;
    }
    uvec3 differing = uvec3(neighbour) ^ cell;
    int top = max(findMSB(differing.x), max(findMSB(differing.y), findMSB(differing.z)));
    uint shared_level = uint(int(push.level) - 1 - top);
    uint at = 0u;
    [[unroll]] for (uint l = 0u; l < VOXGI_OCTREE_MAX_LEVELS; ++l) {
        if (l == shared_level) {
            at = path[l];
        }
    }
    for (uint l = shared_level + 1u; l <= push.level; ++l) {
        uint first_child = child_word(at) & ~VOXGI_NODE_FLAG;
        if (first_child == 0u) {
            return INVALID_NODE;
        }
        uvec3 bit = (uvec3(neighbour) >> (push.level - l)) & 1u;
        at = first_child + (bit.x | (bit.y << 1u) | (bit.z << 2u));
    }
    return at;
}

// Fills path and first_children for node `node` at cell `cell` of push.level.
void find_neighbour_children(uint node, uvec3 cell) {
    block_outside_low = equal(cell, uvec3(0u));
    block_outside_high = equal(cell, uvec3((1u << push.level) - 1u));
    find_path(cell);
    [[unroll]] for (int n = 0; n < 27; ++n) {
        ivec3 offset = ivec3(n % 3, (n / 3) % 3, n / 9) - 1;
        uint neighbour = offset == ivec3(0) ? node : neighbour_node(ivec3(cell) + offset, cell);
        first_children[n] = neighbour == INVALID_NODE ? 0u : child_word(neighbour) & ~VOXGI_NODE_FLAG;
    }
}

// The node of cell 2 cell - 1 + (i & 3, i >> 2 & 3, i >> 4) of level push.level + 1 (child `bit`
// of the neighbour at `parent`, -1..1 per axis), or INVALID_NODE; after find_neighbour_children.
uint block_node(int i) {
    ivec3 child = ivec3(i & 3, (i >> 2) & 3, i >> 4) - 1;
    ivec3 parent = child >> 1;
    ivec3 bit = child & 1;
    uint first_child = first_children[(parent.x + 1) + 3 * (parent.y + 1) + 9 * (parent.z + 1)];
    return first_child == 0u ? INVALID_NODE : first_child + uint(bit.x | (bit.y << 1) | (bit.z << 2));
}

// The grid's edge in a brick's filter (the radiance module's docs): replaces `part` of each
// cell of the 4^3 block `values` (indexed x | y << 2 | z << 4) that lies outside the grid,
// across every axis but `keep` (-1: every axis), with the block's nearest cell inside it; along
// `keep` a cell outside stays as loaded (empty). `part` is `.xyzw` for a whole vec4, or `[a]`
// for component a of per-axis values (keep a). Indices stay constants, so the block stays in
// registers.
#define CLAMP_BLOCK_TO_GRID(values, keep, part)                                                \
    [[unroll]] for (int clamp_axis = 0; clamp_axis < 3; ++clamp_axis) {                        \
        if (clamp_axis == (keep)) {                                                            \
            continue;                                                                          \
        }                                                                                      \
        [[unroll]] for (int clamp_i = 0; clamp_i < 64; ++clamp_i) {                            \
            int clamp_layer = (clamp_i >> (2 * clamp_axis)) & 3;                               \
            int clamp_stride = 1 << (2 * clamp_axis);                                          \
            if (clamp_layer == 0 && block_outside_low[clamp_axis]) {                           \
                values[clamp_i] part = values[clamp_i + clamp_stride] part;                    \
            }                                                                                  \
            if (clamp_layer == 3 && block_outside_high[clamp_axis]) {                          \
                values[clamp_i] part = values[clamp_i - clamp_stride] part;                    \
            }                                                                                  \
        }                                                                                      \
    }

#endif
