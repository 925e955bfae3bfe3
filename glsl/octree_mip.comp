#version 450
#extension GL_EXT_control_flow_attributes : require
// Filters the values of level `push.level` from its children (the level below is done): opacity
// is the children's mean opacity, i.e. the covered fraction; colours are premultiplied by
// opacity, so a plain mean keeps empty space from darkening them. The directional opacity
// composites the children along each face (opacity.glsl).
// Reads the children's child words, values and opacity as texels (see octree_common.glsl).
#define VOXGI_OCTREE_TEXEL_SET 1
#include "octree_common.glsl"
#include "quantize.glsl"
layout(local_size_x = VOXGI_OCTREE_LOCAL_SIZE) in;

void main() {
    OctreeLevel level = state.levels[push.level];
    if (gl_GlobalInvocationID.x >= level.node_count) {
        return;
    }
    uint node = level.first_node + gl_GlobalInvocationID.x;
    uint first_child = child_word(node) & ~VOXGI_NODE_FLAG;
    if (first_child == 0u) {
        store_node_opacity(node, 0u);
        return;  // empty, or an unfinished path after an overflow: stays zero
    }
    vec4 albedo = vec4(0.0);
    vec4 emission = vec4(0.0);
    vec3 normal = vec3(0.0);
    uint leaves = 0u;
    uint child_opacity_bits[8];
    for (uint c = 0u; c < 8u; ++c) {
        uvec4 child;
        load_node(first_child + c, push.level + 1u, true, child, child_opacity_bits[c]);
        vec4 child_albedo = unpackUnorm4x8(child.x);
        vec4 child_normal = unpackUnorm4x8(child.y);
        albedo += child_albedo;
        emission += unpackUnorm4x8(child.z);
        // Normals are directions: weight each by how much of the child is covered.
        normal += (child_normal.xyz * 2.0 - 1.0) * child_albedo.a;
        leaves += child.w;
    }
    albedo /= 8.0;
    emission /= 8.0;
    float length_normal = length(normal);
    vec3 unit_normal = length_normal > 0.0 ? normal / length_normal : vec3(0.0);
    vec3 child_opacity[8];
    [[unroll]] for (uint c = 0u; c < 8u; ++c) {
        child_opacity[c] = axis_opacity(child_opacity_bits[c]);
    }
    vec3 opacity;
    [[unroll]] for (uint axis = 0u; axis < 3u; ++axis) {
        float children[8];
        [[unroll]] for (uint c = 0u; c < 8u; ++c) {
            children[c] = child_opacity[c][axis];
        }
        opacity[axis] = filter_axis_opacity(children, axis);
    }
    store_node_opacity(node, pack_axis_opacity(opacity));
    store_node_values(node, uvec4(pack_rgba8(albedo),
                              pack_rgba8(vec4(unit_normal * 0.5 + 0.5, albedo.a)),
                              pack_rgba8(vec4(emission.rgb, albedo.a)),
                              leaves));
}
