#version 450
// Turns each leaf's sums into its value (the means) and marks the leaf's child word occupied
// (VOXGI_LEAF_OCCUPIED, opaque from every side) or empty.
// Reads the leaf accumulators as texels (see octree_common.glsl).
#define VOXGI_OCTREE_TEXEL_SET 1
#include "octree_common.glsl"
#include "quantize.glsl"
#include "leaf_accumulator.glsl"
layout(local_size_x = VOXGI_OCTREE_LOCAL_SIZE) in;

// A leaf accumulator word, read as its two 32-bit fields.
#define LEAF_WORD(texels, leaf) packUint2x32(imageLoad(texels, int(leaf)).xy)

void main() {
    OctreeLevel level = state.levels[push.leaf_level];
    uint leaf = gl_GlobalInvocationID.x;
    if (leaf >= level.node_count) {
        return;
    }
    uint node = level.first_node + leaf;
    uint64_t count_albedo = leaf < push.leaf_capacity ? LEAF_WORD(leaf_count_albedo_texels, leaf) : uint64_t(0);
    uint count = leaf_count(count_albedo);
    if (count == 0u) {
        // An empty sibling of an occupied leaf, or one beyond the accumulators. No leaf's
        // opacity is stored (load_node in octree_common.glsl).
        push.nodes.at[node] = 0u;
        store_node_values(node, uvec4(0u));
        return;
    }
    // Sums the leaves do not accumulate read as 0 (their arrays are placeholders).
    bool emits = accumulates(VOXGI_ATTRIBUTE_EMISSION);
    vec3 albedo = vec3(leaf_sums(count_albedo));
    vec3 normal = accumulates(VOXGI_ATTRIBUTE_NORMAL) ? vec3(leaf_sums(LEAF_WORD(leaf_normal_texels, leaf))) : vec3(0.0);
    vec3 emission = emits ? vec3(leaf_sums(LEAF_WORD(leaf_emission_texels, leaf))) : vec3(0.0);
    if (count == VOXGI_LEAF_MOVED) {
        // A crowded leaf: its count and albedo moved to the slot; the slot adds to the rest.
        uint word = crowded_slot(count_albedo) * VOXGI_CROWDED_LEAF_WORDS;
        uvec2 count_red = unpackUint2x32(push.leaf_crowded.at[word + CROWDED_COUNT_RED]);
        count = count_red.x;
        albedo = vec3(count_red.y, unpackUint2x32(push.leaf_crowded.at[word + CROWDED_GREEN_BLUE]));
        normal += crowded_rgb(word + CROWDED_NORMAL);
        emission += crowded_rgb(word + CROWDED_EMISSION);
    }
    float scale = 1.0 / (float(count) * float(VOXGI_ATTRIBUTE_QUANTIZATION));
    uint emitted = pack_rgba8(vec4(emission * scale, 1.0));
    uint packed_albedo = pack_rgba8(vec4(albedo * scale, 1.0));
    uint packed_normal = pack_rgba8(vec4(normal * scale, 1.0));
    push.nodes.at[node] = VOXGI_LEAF_OCCUPIED;
    store_node_values(node, uvec4(packed_albedo, packed_normal, emitted, 1u));
    if (push.keeps_surfaces != 0u) {
        push.leaf_emitted.at[leaf_surface_word(leaf)] = packed_albedo;
        push.leaf_emitted.at[leaf_surface_word(leaf) + 1u] = packed_normal;
    }
    if (emits) {
        push.leaf_emitted.at[leaf] = emitted;
    }
}
