#version 450
// Turns each leaf's sums into its value (the means, opacity 1 from every side) and marks the
// leaf's child word occupied (VOXGI_LEAF_OCCUPIED) or empty.
#include "octree_common.glsl"
#include "quantize.glsl"
layout(local_size_x = VOXGI_OCTREE_LOCAL_SIZE) in;

void main() {
    OctreeLevel level = state.levels[push.leaf_level];
    uint leaf = gl_GlobalInvocationID.x;
    if (leaf >= level.node_count) {
        return;
    }
    uint node = level.first_node + leaf;
    uint base = leaf * VOXGI_LEAF_COUNT_ALBEDO_WORDS;
    uint count = leaf < push.leaf_capacity ? push.leaf_count_albedo.at[base] : 0u;
    if (count == 0u) {
        // An empty sibling of an occupied leaf, or one beyond the accumulators.
        push.nodes.at[node] = 0u;
        push.node_values.at[node] = uvec4(0u);
        push.node_opacity.at[node] = uvec2(0u);
        return;
    }
    float scale = 1.0 / (float(count) * float(VOXGI_ATTRIBUTE_QUANTIZATION));
    uint sums = leaf * VOXGI_LEAF_SUM_WORDS;
    vec3 albedo = vec3(push.leaf_count_albedo.at[base + 1u], push.leaf_count_albedo.at[base + 2u], push.leaf_count_albedo.at[base + 3u]);
    vec3 normal = vec3(push.leaf_normal.at[sums], push.leaf_normal.at[sums + 1u], push.leaf_normal.at[sums + 2u]);
    vec3 emission = push.emission == 0u ? vec3(0.0)
                  : vec3(push.leaf_emission.at[sums], push.leaf_emission.at[sums + 1u], push.leaf_emission.at[sums + 2u]);
    uint emitted = pack_rgba8(vec4(emission * scale, 1.0));
    push.nodes.at[node] = VOXGI_LEAF_OCCUPIED;
    push.node_values.at[node] = uvec4(pack_rgba8(vec4(albedo * scale, 1.0)), pack_rgba8(vec4(normal * scale, 1.0)), emitted, 1u);
    if (push.emission != 0u) {
        push.leaf_emitted.at[leaf] = emitted;
    }
    push.node_opacity.at[node] = uvec2(0xffffffffu, 0x0000ffffu);  // opaque from every side
}
