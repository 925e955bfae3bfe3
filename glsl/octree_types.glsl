// The octree build's state as later passes read it (per-level node ranges and their dispatch
// sizes). Twins in src/passes/octree.rs, checked by tests/shaders.rs.
#ifndef VOXGI_OCTREE_TYPES
#define VOXGI_OCTREE_TYPES

struct OctreeLevel {
    uint first_node;
    uint node_count;
    uint pad0;
    uint pad1;
};

struct DispatchArgs {
    uint x;
    uint y;
    uint z;
    uint pad;
};

struct OctreeState {
    uint tile_count;        // tiles requested so far, including any beyond the capacity
    uint fragment_count;    // fragments in the list (at most its capacity)
    uint crowded_leaves;    // crowded slots handed out (see leaf_accumulator.glsl)
    uint pad1;
    DispatchArgs fragment_dispatch;  // one invocation per fragment
    DispatchArgs crowded_dispatch;   // one invocation per crowded-fragment word where any is set
    OctreeLevel levels[VOXGI_OCTREE_MAX_LEVELS];
    DispatchArgs level_dispatch[VOXGI_OCTREE_MAX_LEVELS];  // one invocation per node of a level
};

#endif
