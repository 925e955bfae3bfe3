// The sparse voxel octree's buffers and traversal, shared by the build passes. The structs have
// #[repr(C)] twins in src/passes/octree.rs, checked by tests/shaders.rs.
//
// Node 0 is the root; every other node lives in a tile of 8 siblings, tile t holding nodes
// 1 + 8t .. 8 + 8t in octant order (x | y << 1 | z << 2). A node's child word is 0 for a node
// without children, else the index of its first child, with VOXGI_NODE_FLAG set while the build
// has marked it for subdivision. The nodes of one level are contiguous.
#extension GL_GOOGLE_include_directive : require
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
    uint pad1;
    uint pad2;
    // The arrays that grow with the scene, by address (see device_arrays.glsl):
    UintArray nodes;            // child words (see octree_nodes.glsl)
    FragmentArray fragments;    // the voxelizer's fragment list
    // Per fragment: the node it lies in on the level the last flag pass worked on, so that
    // each level's pass steps one level down instead of walking from the root.
    UintArray fragment_nodes;
    // Per node: albedo RGB premultiplied by opacity + opacity, normal (n * 0.5 + 0.5) +
    // opacity, emission RGB premultiplied + opacity, and the number of leaves below.
    Uvec4Array node_values;
    // Per leaf (indexed from the leaf level's first node): the fragment count and albedo sums,
    // the normal sums and the emission sums, of 8-bit quantized values.
    UintArray leaf_count_albedo;
    UintArray leaf_normal;
    UintArray leaf_emission;
    // Per node: its cell coordinates on its level, packed 10 bits per axis.
    UintArray node_cells;
    // Per node: its opacity seen along each of the six faces (see opacity.glsl), 8 bits each.
    Uvec2Array node_opacity;
} push;

layout(set = 0, binding = 0) buffer VoxelizeStatsBlock { VoxelizeStats voxelize_stats; };
layout(set = 0, binding = 1) coherent buffer State { OctreeState state; };

#include "octree_nodes.glsl"

// The level-`level` node that holds voxel v, one step below `parent` (the node at level - 1
// that holds it; ignored at the root), or INVALID_NODE if that path is missing (only after a
// capacity overflow).
uint step_down(uint parent, uvec3 v, uint level) {
    if (level == 0u) {
        return 0u;
    }
    if (parent == INVALID_NODE) {
        return INVALID_NODE;
    }
    uint first_child = push.nodes.at[parent] & ~VOXGI_NODE_FLAG;
    if (first_child == 0u) {
        return INVALID_NODE;
    }
    uvec3 bit = (v >> (push.leaf_level - level)) & 1u;
    return first_child + (bit.x | (bit.y << 1u) | (bit.z << 2u));
}

DispatchArgs groups_for(uint invocations) {
    return DispatchArgs((invocations + VOXGI_OCTREE_WORKGROUP_SIZE - 1u) / VOXGI_OCTREE_WORKGROUP_SIZE, 1u, 1u, 0u);
}
