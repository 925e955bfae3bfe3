// The octree's radiance (premultiplied by opacity, and the opacity): one RGBA32F value per leaf
// (isotropic) and `faces` per interior node, filtered up the levels (see filter_children), the
// leaves' injection accumulators, and the radiance bricks: one 3D image holding the faces side
// by side along x. Shared by the radiance_*_octree.comp passes, which all use this one set.
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_shader_explicit_arithmetic_types_int64 : require
#define VOXGI_INT64
#include "constants.glsl"
#include "octree_types.glsl"
#include "radiance_types.glsl"

// The build's state as a uniform block: its level ranges, indexed by push constants, are one
// load for all invocations (a storage buffer llvmpipe loads invocation by invocation).
layout(set = 0, binding = 0) uniform State { OctreeState state; };
// The injection sums: 64-bit fixed-point integers, whose totals do not depend on the order of
// the atomics that add them (see inject_light_body.glsl).
layout(set = 0, binding = 1) readonly buffer SumRed { uint64_t sum_red[]; };
layout(set = 0, binding = 2) readonly buffer SumGreen { uint64_t sum_green[]; };
layout(set = 0, binding = 3) readonly buffer SumBlue { uint64_t sum_blue[]; };
layout(set = 0, binding = 4) readonly buffer SumWeight { uint64_t sum_weight[]; };
#ifdef VOXGI_PACKED_RADIANCE_BRICKS
layout(set = 0, binding = 5, r11f_g11f_b10f) uniform writeonly image3D radiance_bricks;  // alpha dropped
// The octree's directional opacity bricks (x, y, z in red, green, blue), laid out like one face.
layout(set = 0, binding = 9, rgba8) uniform readonly image3D opacity_bricks;
#else
layout(set = 0, binding = 5, rgba16f) uniform writeonly image3D radiance_bricks;
#endif
// What every pass here only reads, as texel buffers (see device_arrays.glsl): the child words,
// and the leaf and interior radiance that the mip and brick fill read below the level they write.
layout(set = 0, binding = 6, r32ui) uniform readonly uimageBuffer child_word_texels;
layout(set = 0, binding = 7, rgba32f) uniform readonly imageBuffer leaf_radiance_texels;
layout(set = 0, binding = 8, rgba32f) uniform readonly imageBuffer interior_radiance_texels;
// The lit-side lobes' injection sums (three per slot) and each leaf's lobe, where the storage
// keeps them (RenderSettings::lit_side_lobes; placeholders otherwise): xyz the lit surface's
// normal weighted like its radiance, in the units of the leaf's radiance.
layout(set = 0, binding = 10) readonly buffer SumLobe { uint64_t sum_lobe[]; };
layout(set = 0, binding = 11) buffer LeafLobes { vec4 leaf_lobes[]; };
#define VOXGI_CHILD_WORD_TEXELS

#include "octree_nodes.glsl"

layout(local_size_x = VOXGI_OCTREE_LOCAL_SIZE) in;

// This invocation's node on level `level` (one invocation per node, dispatched indirectly from
// the build's per-level arguments; with VOXGI_RADIANCE_CHANGED_ONLY one per node of the level's
// list of nodes to update, radiance_changed_octree.comp), or INVALID_NODE past the level's end.
uint level_node(uint level) {
    OctreeLevel range = state.levels[level];
    if ((push.flags & VOXGI_RADIANCE_CHANGED_ONLY) != 0u) {
        uint count = push.changed_box.at[VOXGI_CHANGED_LEVEL_ARGS_WORD + 4u * level + 3u];
        return gl_GlobalInvocationID.x < count
            ? push.changed_box.at[VOXGI_CHANGED_NODES_WORD + range.first_node + gl_GlobalInvocationID.x]
            : INVALID_NODE;
    }
    return gl_GlobalInvocationID.x < range.node_count ? range.first_node + gl_GlobalInvocationID.x : INVALID_NODE;
}

// The slot of leaf `node` in the per-leaf arrays.
uint leaf_slot(uint node) {
    return node - state.levels[push.leaf_level].first_node;
}

// A leaf's radiance (leaves, from node `first_leaf` on, the leaf level's first node, are
// isotropic) and an interior node's as seen along face `face`: two functions, not one with a
// run-time test, since llvmpipe runs both sides of a branch, and every pass that reads them
// knows which kind it reads (a specialization constant).
vec4 leaf_radiance_of(uint node, uint first_leaf) {
    return imageLoad(leaf_radiance_texels, int(node - first_leaf));
}

vec4 interior_radiance_of(uint node, uint face) {
    return imageLoad(interior_radiance_texels, int(node * push.faces + min(face, push.faces - 1u)));
}

// Leaf `node`'s value on the lobe face, its radiance being `radiance` (lobe_face_value).
vec4 leaf_lobe_value(uint node, uint first_leaf, vec4 radiance) {
    return lobe_face_value(leaf_lobes[node - first_leaf].xyz, radiance);
}
