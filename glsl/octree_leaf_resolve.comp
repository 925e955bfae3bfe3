#version 450
// Turns each leaf's sums into its value (the means, opacity 1 from every side) and marks the
// leaf's child word occupied (VOXGI_LEAF_OCCUPIED) or empty.
// Reads the leaf accumulators as texels (see octree_common.glsl).
#define VOXGI_OCTREE_TEXEL_SET 1
#include "octree_common.glsl"
#include "quantize.glsl"
layout(local_size_x = VOXGI_OCTREE_LOCAL_SIZE) in;

// The RGB sums of a normal or emission accumulator: red and green in its first word, blue in
// its second (see add_rgb in octree_leaf_write.comp).
#define RGB_SUMS(sums, word) vec3(imageLoad(sums, int(word)).xy, imageLoad(sums, int(word + 1u)).x)

void main() {
    OctreeLevel level = state.levels[push.leaf_level];
    uint leaf = gl_GlobalInvocationID.x;
    if (leaf >= level.node_count) {
        return;
    }
    uint node = level.first_node + leaf;
    uint word = leaf * VOXGI_LEAF_ACCUMULATOR_WORDS;
    uvec2 count_red = leaf < push.leaf_capacity ? imageLoad(leaf_count_albedo_texels, int(word)).xy : uvec2(0u);
    uint count = count_red.x;
    if (count == 0u) {
        // An empty sibling of an occupied leaf, or one beyond the accumulators.
        push.nodes.at[node] = 0u;
        store_node_values(node, uvec4(0u));
        store_node_opacity(node, 0u);
        return;
    }
    float scale = 1.0 / (float(count) * float(VOXGI_ATTRIBUTE_QUANTIZATION));
    // Sums the leaves do not accumulate read as 0 (their arrays are placeholders).
    bool emits = accumulates(VOXGI_ATTRIBUTE_EMISSION);
    vec3 albedo = accumulates(VOXGI_ATTRIBUTE_ALBEDO)
                      ? vec3(count_red.y, imageLoad(leaf_count_albedo_texels, int(word + 1u)).xy) : vec3(0.0);
    vec3 normal = accumulates(VOXGI_ATTRIBUTE_NORMAL) ? RGB_SUMS(leaf_normal_texels, word) : vec3(0.0);
    vec3 emission = emits ? RGB_SUMS(leaf_emission_texels, word) : vec3(0.0);
    uint emitted = pack_rgba8(vec4(emission * scale, 1.0));
    push.nodes.at[node] = VOXGI_LEAF_OCCUPIED;
    store_node_values(node, uvec4(pack_rgba8(vec4(albedo * scale, 1.0)), pack_rgba8(vec4(normal * scale, 1.0)), emitted, 1u));
    if (emits) {
        push.leaf_emitted.at[leaf] = emitted;
    }
    store_node_opacity(node, OPAQUE_AXIS_OPACITY);
}
