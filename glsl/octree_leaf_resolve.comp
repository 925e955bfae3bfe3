#version 450
// Turns each leaf's sums into its value (the means, opacity 1 from every side) and marks the
// leaf's child word occupied (VOXGI_LEAF_OCCUPIED) or empty.
#include "octree_common.glsl"
#include "quantize.glsl"
layout(local_size_x = VOXGI_OCTREE_LOCAL_SIZE) in;

// The RGB sums of a normal or emission accumulator (see add_rgb in octree_leaf_write.comp).
vec3 rgb_sums(Uint64Array sums, uint word) {
    uint64_t red_green = sums.at[word];
    return vec3(leaf_field(red_green, 0u), leaf_field(red_green, 1u), leaf_field(sums.at[word + 1u], 0u));
}

void main() {
    OctreeLevel level = state.levels[push.leaf_level];
    uint leaf = gl_GlobalInvocationID.x;
    if (leaf >= level.node_count) {
        return;
    }
    uint node = level.first_node + leaf;
    uint word = leaf * VOXGI_LEAF_ACCUMULATOR_WORDS;
    uint64_t count_red = leaf < push.leaf_capacity ? push.leaf_count_albedo.at[word] : uint64_t(0u);
    uint count = leaf_field(count_red, 0u);
    if (count == 0u) {
        // An empty sibling of an occupied leaf, or one beyond the accumulators.
        push.nodes.at[node] = 0u;
        store_node_values(node, uvec4(0u));
        store_node_opacity(node, uvec2(0u));
        return;
    }
    float scale = 1.0 / (float(count) * float(VOXGI_ATTRIBUTE_QUANTIZATION));
    uint64_t green_blue = push.leaf_count_albedo.at[word + 1u];
    vec3 albedo = vec3(leaf_field(count_red, 1u), leaf_field(green_blue, 0u), leaf_field(green_blue, 1u));
    vec3 normal = rgb_sums(push.leaf_normal, word);
    vec3 emission = push.emission == 0u ? vec3(0.0) : rgb_sums(push.leaf_emission, word);
    uint emitted = pack_rgba8(vec4(emission * scale, 1.0));
    push.nodes.at[node] = VOXGI_LEAF_OCCUPIED;
    store_node_values(node, uvec4(pack_rgba8(vec4(albedo * scale, 1.0)), pack_rgba8(vec4(normal * scale, 1.0)), emitted, 1u));
    if (push.emission != 0u) {
        push.leaf_emitted.at[leaf] = emitted;
    }
    store_node_opacity(node, uvec2(0xffffffffu, 0x0000ffffu));  // opaque from every side
}
