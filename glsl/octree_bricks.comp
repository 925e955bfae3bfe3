#version 450
// Fills the 3^3 bricks of every node of level `push.level` (above the leaves): samples at the
// node's corners, edge and face midpoints and centre, each from the 8 cells of the level below
// that meet there (cells the octree lacks are empty; for the directional opacity, cells outside
// the grid take the nearest inside it along every axis but the one it composites along:
// CLAMP_BLOCK_TO_GRID). Albedo and emission are premultiplied by opacity and averaged; the normal is the opacity-weighted mean direction. Neighbouring nodes
// compute a shared face's samples from the same 8 cells, so their bricks agree there and
// hardware trilinear sampling shows no seams. The directional opacity bricks hold, per axis, the
// opacity of a cell of this level centred at the sample, composited from the same 8 cells
// (opacity.glsl).
// Child words, node values and opacity as texel buffers (set 1 is the brick pool's).
#define VOXGI_OCTREE_TEXEL_SET 2
#include "octree_common.glsl"
#include "octree_neighbours.glsl"
layout(set = 1, binding = 0, rgba8) uniform writeonly image3D albedo_bricks;
layout(set = 1, binding = 1, rgba8) uniform writeonly image3D normal_bricks;
layout(set = 1, binding = 2, rgba8) uniform writeonly image3D emission_bricks;
// The directional opacity along x, y and z in red, green and blue (axis_opacity in opacity.glsl).
layout(set = 1, binding = 3, rgba8) uniform writeonly image3D opacity_bricks;
layout(local_size_x = VOXGI_OCTREE_LOCAL_SIZE) in;

void main() {
    OctreeLevel level = state.levels[push.level];
    if (gl_GlobalInvocationID.x >= level.node_count) {
        return;
    }
    uint node = level.first_node + gl_GlobalInvocationID.x;
    ivec3 cell = ivec3(node_cell(push.node_cells, node));
    ivec3 origin = brick_origin(node);
    bool emission = (push.brick_flags & VOXGI_BRICK_EMISSION) != 0u;
    bool normals = (push.brick_flags & VOXGI_BRICK_NORMAL) != 0u;
    bool albedos = (push.brick_flags & VOXGI_BRICK_ALBEDO) != 0u;
    // A pool with only the directional opacity (the GI frame's) needs no node values.
    bool attributes = albedos || normals || emission;

    // The 27 samples read the 4^3 cells of the level below around this node (see
    // octree_neighbours.glsl), each fetched once.
    find_neighbour_children(node, uvec3(cell));
    vec4 albedo_of[64];
    vec3 opacity_of[64];
    vec4 emission_of[64];
    vec3 weighted_normal_of[64];
    [[unroll]] for (int i = 0; i < 64; ++i) {
        uint around = block_node(i);
        uvec4 value = uvec4(0u);
        uint opacity_bits = 0u;
        if (around != INVALID_NODE) {
            load_node(around, push.level + 1u, attributes, value, opacity_bits);
        }
        opacity_of[i] = axis_opacity(opacity_bits);
        albedo_of[i] = unpackUnorm4x8(value.x);
        weighted_normal_of[i] = (unpackUnorm4x8(value.y).xyz * 2.0 - 1.0) * albedo_of[i].a;
        emission_of[i] = unpackUnorm4x8(value.z);
    }
    CLAMP_BLOCK_TO_GRID(opacity_of, 0, [0])
    CLAMP_BLOCK_TO_GRID(opacity_of, 1, [1])
    CLAMP_BLOCK_TO_GRID(opacity_of, 2, [2])

    [[unroll]] for (int i = 0; i < 27; ++i) {
        ivec3 sample_offset = ivec3(i % 3, (i / 3) % 3, i / 9);
        // The sample sits where 8 cells of the level below meet: cells sample_offset + {0,1}^3
        // of the 4^3 block.
        vec4 albedo = vec4(0.0);
        vec4 light = vec4(0.0);
        vec3 direction = vec3(0.0);
        [[unroll]] for (int j = 0; j < 8; ++j) {
            ivec3 c = sample_offset + ivec3(j & 1, (j >> 1) & 1, j >> 2);
            int index = c.x | (c.y << 2) | (c.z << 4);
            albedo += albedo_of[index];
            direction += weighted_normal_of[index];
            light += emission_of[index];
        }
        albedo /= 8.0;
        float length_direction = length(direction);
        vec3 unit_normal = length_direction > 0.0 ? direction / length_direction : vec3(0.0);
        if (albedos) {
            imageStore(albedo_bricks, origin + sample_offset, albedo);
        }
        if (normals) {
            imageStore(normal_bricks, origin + sample_offset, vec4(unit_normal * 0.5 + 0.5, albedo.a));
        }
        if (emission) {
            imageStore(emission_bricks, origin + sample_offset, vec4((light / 8.0).rgb, albedo.a));
        }
        vec3 opacity;
        [[unroll]] for (uint axis = 0u; axis < 3u; ++axis) {
            float children[8];
            [[unroll]] for (int j = 0; j < 8; ++j) {
                ivec3 c = sample_offset + ivec3(j & 1, (j >> 1) & 1, j >> 2);
                children[j] = opacity_of[c.x | (c.y << 2) | (c.z << 4)][axis];
            }
            opacity[axis] = filter_axis_opacity(children, axis);
        }
        imageStore(opacity_bricks, origin + sample_offset, vec4(opacity, 0.0));
    }
}
