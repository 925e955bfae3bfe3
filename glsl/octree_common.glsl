// The sparse voxel octree's buffers and traversal, shared by the build passes. The structs have
// #[repr(C)] twins in src/passes/octree.rs, checked by tests/shaders.rs.
//
// Node 0 is the root; every other node lives in a tile of 8 siblings, tile t holding nodes
// 1 + 8t .. 8 + 8t in octant order (x | y << 1 | z << 2). Child words: see octree_nodes.glsl.
// The nodes of one level are contiguous.
//
// What tracing reads after the build is the child words, the tile cells and, for scenes that
// emit, the leaves' emission; the node values and directional opacity are build scratch that
// the brick fill turns into bricks.
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_shader_explicit_arithmetic_types_int64 : require
#extension GL_EXT_shader_atomic_int64 : require
#define VOXGI_INT64
#include "constants.glsl"
#include "voxel_types.glsl"
#include "device_arrays.glsl"
#include "opacity.glsl"

#include "octree_types.glsl"

layout(push_constant) uniform OctreePush {
    uint level;           // the level this dispatch works on
    uint leaf_level;      // log2 of the grid resolution
    uint tile_capacity;   // tiles the node pool holds
    uint fragment_capacity;
    uint leaf_capacity;   // leaves the accumulators hold
    uint brick_flags;     // VOXGI_BRICK_* bits for the brick pass
    uint attributes;      // VOXGI_ATTRIBUTE_* bits: the sums the leaves accumulate (see
                          // OctreePush::attributes in src/passes/octree.rs)
    uint keeps_surfaces;  // 1: the leaf resolve writes each leaf's surface after the emission in
                          // leaf_emitted (leaf_surface_word)
    // The arrays that grow with the scene, by address (see device_arrays.glsl):
    UintArray nodes;            // child words (see octree_nodes.glsl)
    // Which cells of each level above the leaves hold a fragment: one bit per cell in Morton
    // order, the levels' bitmaps back to back (see occupancy_word below).
    UintArray occupancy;
    // Per node: albedo RGB premultiplied by opacity + opacity, normal (n * 0.5 + 0.5) +
    // opacity, emission RGB premultiplied + opacity, and the number of leaves below.
    U64vec2Array node_values;
    // Per leaf (indexed from the leaf level's first node), one word each: the fragment count
    // and albedo sums, the normal sums and the emission sums, of 8-bit quantized values (see
    // leaf_accumulator.glsl).
    Uint64Array leaf_count_albedo;
    Uint64Array leaf_normal;
    Uint64Array leaf_emission;
    // Per crowded slot, VOXGI_CROWDED_LEAF_WORDS words (see leaf_accumulator.glsl).
    Uint64Array leaf_crowded;
    // One bit per fragment: set by the leaf write where the fragment's leaf was full.
    UintArray crowded_fragments;
    // Per tile: its parent's cell coordinates, packed 10 bits per axis (node_cell in
    // octree_nodes.glsl gives any node's).
    UintArray node_cells;
    // Per node: its opacity seen along each axis (see axis_opacity in opacity.glsl).
    UintArray node_opacity;
    // Per leaf, for scenes that emit: its mean emission (RGBA8, relative to the scene's
    // brightest emitter), which every radiance update adds; then, where the octree keeps them
    // (keeps_surfaces, for light bounced between the voxels), each leaf's surface: its mean
    // albedo and its mean normal * 0.5 + 0.5, RGBA8, two words (leaf_surface_word).
    UintArray leaf_emitted;
    // The nodes of level node_index_level() by cell, in Morton order (INVALID_NODE where the
    // octree has none): build scratch for the leaf write's lookups.
    UintArray node_index;
} push;

layout(set = 0, binding = 0) buffer VoxelizeStatsBlock { VoxelizeStats voxelize_stats; };
layout(set = 0, binding = 1) coherent buffer State { OctreeState state; };

// The level's flag, tile offsets and allocate passes define VOXGI_OCTREE_GROUP_TILES as the set
// they push it in, after the texel buffers (`Octree::texel_descriptors`): per workgroup of the
// level's dispatch, the nodes it flagged, then the first tile they take. Build scratch.
#ifdef VOXGI_OCTREE_GROUP_TILES
layout(set = VOXGI_OCTREE_GROUP_TILES, binding = 8) buffer GroupTiles { uint group_tiles[]; };
#endif

// A pass that only reads arrays an earlier pass wrote defines VOXGI_OCTREE_TEXEL_SET (the set
// it binds them at) before including this: it then fetches them as texel buffers, which
// llvmpipe loads without looping over the lanes, where an addressed load loops over them one
// component at a time. The bindings are `Octree::texel_descriptors` in src/passes/octree.rs.
#ifdef VOXGI_OCTREE_TEXEL_SET
layout(set = VOXGI_OCTREE_TEXEL_SET, binding = 0, r32ui) uniform readonly uimageBuffer child_word_texels;
layout(set = VOXGI_OCTREE_TEXEL_SET, binding = 1, rgba32ui) uniform readonly uimageBuffer node_value_texels;
layout(set = VOXGI_OCTREE_TEXEL_SET, binding = 2, r32ui) uniform readonly uimageBuffer node_opacity_texels;
layout(set = VOXGI_OCTREE_TEXEL_SET, binding = 3, r32ui) uniform readonly uimageBuffer node_index_texels;
// The leaf accumulators' 64-bit words as their two 32-bit fields.
layout(set = VOXGI_OCTREE_TEXEL_SET, binding = 4, rg32ui) uniform readonly uimageBuffer leaf_count_albedo_texels;
layout(set = VOXGI_OCTREE_TEXEL_SET, binding = 5, rg32ui) uniform readonly uimageBuffer leaf_normal_texels;
layout(set = VOXGI_OCTREE_TEXEL_SET, binding = 6, rg32ui) uniform readonly uimageBuffer leaf_emission_texels;
// One VoxelFragment a texel.
layout(set = VOXGI_OCTREE_TEXEL_SET, binding = 7, rgba32ui) uniform readonly uimageBuffer fragment_texels;
#define VOXGI_CHILD_WORD_TEXELS
#endif

#include "octree_nodes.glsl"

// The first of leaf `leaf`'s two surface words in leaf_emitted: after the emission's words,
// where the leaves accumulate emission (Octree::leaf_surface_address in src/passes/octree).
uint leaf_surface_word(uint leaf) {
    return ((push.attributes & VOXGI_ATTRIBUTE_EMISSION) != 0u ? push.leaf_capacity : 0u) + 2u * leaf;
}

// Spreads the 10 bits of x to every third bit.
uint spread_bits(uint x) {
    x &= 0x3ffu;
    x = (x | (x << 16u)) & 0x030000ffu;
    x = (x | (x << 8u)) & 0x0300f00fu;
    x = (x | (x << 4u)) & 0x030c30c3u;
    x = (x | (x << 2u)) & 0x09249249u;
    return x;
}

// A cell's Morton index (x | y << 1 | z << 2 per bit): a cell's 8 children are the 8
// consecutive indices from 8 times its own.
uint morton(uvec3 cell) {
    return spread_bits(cell.x) | (spread_bits(cell.y) << 1u) | (spread_bits(cell.z) << 2u);
}

// The level the node index lists, above the leaves (see NODE_INDEX_LEVEL in src/gpu_constants.rs).
uint node_index_level() {
    return min(max(push.leaf_level, 1u) - 1u, VOXGI_NODE_INDEX_LEVEL);
}

// Words of the occupancy bitmap of `level` (2^(3 level) bits, at least one word).
uint occupancy_words(uint level) {
    return level < 2u ? 1u : 1u << (3u * level - 5u);
}

// The word of the occupancy bitmaps that holds bit `index` of `level`'s.
uint occupancy_word(uint level, uint index) {
    uint first = 0u;
    for (uint l = 0u; l < level; ++l) {
        first += occupancy_words(l);
    }
    return first + index / 32u;
}

// Node values are stored as 64-bit components: llvmpipe stores addressed memory one lane and
// one component at a time, so a uvec4 costs it four passes over the lanes and two 64-bit halves
// two. Passes read them through the texel set (below).
void store_node_values(uint node, uvec4 values) {
    push.node_values.at[node] = u64vec2(packUint2x32(values.xy), packUint2x32(values.zw));
}

void store_node_opacity(uint node, uint opacity) {
    push.node_opacity.at[node] = opacity;
}

#ifdef VOXGI_OCTREE_TEXEL_SET
// What only passes with the texel set read.

// The node of cell `cell` on `level` (at or below node_index_level(), once the build has
// initialised that level), or INVALID_NODE: one lookup in the node index and a walk of the
// levels between, where find_cell walks from the root.
uint find_indexed_cell(uvec3 cell, uint level) {
    uint index_level = node_index_level();
    uint node = imageLoad(node_index_texels, int(morton(cell >> (level - index_level)))).x;
    return node == INVALID_NODE ? INVALID_NODE : descend_to_cell(node, index_level, cell, level);
}

uvec4 load_node_values(uint node) {
    return imageLoad(node_value_texels, int(node));
}

uint load_node_opacity(uint node) {
    return imageLoad(node_opacity_texels, int(node)).x;
}

// The values and directional opacity of `node` on `level`. A leaf's opacity is not stored: it
// is opaque along every axis exactly where it is occupied, which its values' leaf count (1 or
// 0) tells, so the leaf resolve stores one array less and readers of a leaf fetch one.
void load_node(uint node, uint level, bool values_wanted, out uvec4 values, out uint opacity) {
    if (level < push.leaf_level) {
        values = values_wanted ? load_node_values(node) : uvec4(0u);
        opacity = load_node_opacity(node);
    } else {
        uvec4 leaf = load_node_values(node);
        values = values_wanted ? leaf : uvec4(0u);
        opacity = leaf.w != 0u ? OPAQUE_AXIS_OPACITY : 0u;
    }
}
#endif

// Whether the leaves accumulate the VOXGI_ATTRIBUTE_* sums `attribute_bits` names.
bool accumulates(uint attribute_bits) {
    return (push.attributes & attribute_bits) != 0u;
}

// Words of the crowded-fragment bitmap over `fragments` fragments.
uint crowded_words(uint fragments) {
    return (fragments + 31u) / 32u;
}

DispatchArgs groups_for(uint invocations) {
    return DispatchArgs((invocations + VOXGI_OCTREE_WORKGROUP_SIZE - 1u) / VOXGI_OCTREE_WORKGROUP_SIZE, 1u, 1u, 0u);
}
