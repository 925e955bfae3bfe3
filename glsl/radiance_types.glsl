// What light injection and the radiance filter share. Twins in src/passes/inject.rs, checked by
// tests/shaders.rs.
#ifndef VOXGI_RADIANCE_TYPES
#define VOXGI_RADIANCE_TYPES
#include "device_arrays.glsl"

layout(push_constant) uniform RadiancePush {
    vec4 grid_origin;  // world position of the grid's minimum corner; w: voxel size
    uint view;         // the light view injected
    uint light;        // its light
    uint map_size;     // texels along each side of the light-view injection maps
    uint leaf_level;   // log2 of the grid resolution
    uint level;        // the level a filter pass works on
    float emission_scale;  // stored emission is relative to this
    uint faces;        // directions per filtered value: 6 (anisotropic) or 1 (isotropic)
    uint face;         // the direction a dense filter pass works on
    uint running_mean; // 1: the dense grid's emission is a packed running mean
    float radiance_scale;  // radiance is stored multiplied by this (FrameConstants::radiance_scale)
    UintArray leaf_emitted;  // the octree's leaves' emission, for scenes that emit (see octree_common.glsl)
    UintArray node_cells;    // the octree's tiles' parent cells (node_cell in octree_nodes.glsl)
    Vec4Array leaf_radiance;      // the octree's radiance: premultiplied, one value per leaf
    Vec4Array interior_radiance;  // and `faces` per interior node (see radiance_octree.glsl)
    uvec2 first_texel;  // the corner of the light-view rectangle an injection pass covers
    uint sum_set;       // the accumulator set an injection adds to, the first one a resolve reads
    uint sum_sets;      // sets a resolve adds up (one per view of its light where kept per view)
    uint sum_stride;    // slots per accumulator set
    uint flags;         // VOXGI_INJECT_TAKE_BACK, VOXGI_INJECT_MARK_CHANGED, VOXGI_RADIANCE_CHANGED_ONLY
    vec2 sum_scale;     // fixed-point sums (kept per view): units per radiance x weight, per weight
    UintArray changed_box;  // leaves changed since the last update, and the nodes to update (below)
} push;

// The words of `changed_box` (Accumulators::changed): the box of leaves changed since the last
// update (min xyz, max xyz in leaf cells; empty: min above max), from word
// VOXGI_CHANGED_LEVEL_ARGS_WORD per level the dispatch of its nodes to update (x, y, z) and
// their count, then from VOXGI_CHANGED_NODES_WORD those nodes, each level's from its first
// node's index.

// Whether a node of level `level` whose cell is `cell` can depend on a leaf in the changed box:
// its cell widened by `margin` cells of its level each side (a brick reads the cells of the
// level below around its node) meets the box.
bool meets_changed_box(uvec3 cell, uint level, uint margin) {
    uint shift = push.leaf_level - level;
    uvec3 lo = uvec3(push.changed_box.at[0], push.changed_box.at[1], push.changed_box.at[2]);
    uvec3 hi = uvec3(push.changed_box.at[3], push.changed_box.at[4], push.changed_box.at[5]);
    // In leaf cells, as signed values: the widened cell may start below 0.
    ivec3 first = (ivec3(cell) - int(margin)) << shift;
    ivec3 last = ((ivec3(cell) + int(margin) + 1) << shift) - 1;
    return all(lessThanEqual(ivec3(lo), last)) && all(greaterThanEqual(ivec3(hi), first)) && all(lessThanEqual(lo, hi));
}

// The mean of a radiance's channels: what a lit-side lobe is weighted by, and measured against.
float channel_mean(vec3 radiance) {
    return (radiance.r + radiance.g + radiance.b) / 3.0;
}

// A leaf's value on the lobe face (VOXGI_LOBE_FACE) of lobed radiance: its lobe `lobe`, and in
// w its radiance's channel mean, which the lobe is measured against wherever the two are
// filtered together (lobe_share in opacity.glsl).
vec4 lobe_face_value(vec3 lobe, vec4 radiance) {
    return vec4(lobe, channel_mean(radiance.rgb));
}

// Anisotropic filtering: face f holds what a ray travelling along axis f / 2, in the positive
// direction for even f, sees of a cell: its two halves along that axis composited front to
// back (premultiplied: c = c_front + (1 - a_front) c_back, a likewise), averaged over the four
// pairs. Isotropic filtering averages the 8 children instead.
vec4 composite_pair(vec4 front, vec4 back) {
    return front + (1.0 - front.a) * back;
}

// The axis along which face `face` of `faces` composites its children (filter_children), or -1
// where it averages them.
int filtered_axis(uint face, uint faces) {
    if (faces == 1u || face == VOXGI_LOBE_FACE) {
        return -1;
    }
    return int(faces == VOXGI_OPACITY_AXES ? face : face / 2u);
}

// The value of a cell of face `face` of `faces` from its 8 children (octant order
// x | y << 1 | z << 2): 1 face isotropic, VOXGI_OPACITY_AXES one per axis (opacity alone, which
// composites the same both ways), else the six directions, and with VOXGI_LOBED_FACES the lobe
// face VOXGI_LOBE_FACE, averaged like isotropic values.
vec4 filter_children(vec4 children[8], uint face, uint faces) {
    vec4 sum = vec4(0.0);
    int axis = filtered_axis(face, faces);
    if (axis < 0) {
        for (int c = 0; c < 8; ++c) {
            sum += children[c];
        }
        return sum / 8.0;
    }
    bool positive = faces == VOXGI_OPACITY_AXES || (face & 1u) == 0u;
    uint bit = 1u << uint(axis);
    for (uint c = 0u; c < 8u; ++c) {
        if ((c & bit) != 0u) {
            continue;  // each pair once, from its lower child
        }
        vec4 low = children[c];
        vec4 high = children[c | bit];
        sum += positive ? composite_pair(low, high) : composite_pair(high, low);
    }
    return sum / 4.0;
}

// Rare events of light injection, counted so that nothing is lost silently.
struct InjectStats {
    uint texels;          // injection-map texels that saw a surface
    uint outside_volume;  // ... whose surface lies outside the voxel grid (skipped)
    uint missed_voxel;    // ... whose voxel (and its neighbours along the normal) is empty
    uint sums_clamped;    // ... whose fixed-point contribution reached VOXGI_FIXED_SUM_LIMIT
};

#endif
