#version 450
// Fills the 3^3 bricks of every node of level `push.level` (above the leaves): samples at the
// node's corners, edge and face midpoints and centre, each from the 8 cells of the level below
// that meet there (cells the octree lacks are empty). Albedo and emission are premultiplied by
// opacity and averaged; the normal is the opacity-weighted mean direction. Neighbouring nodes
// compute a shared face's samples from the same 8 cells, so their bricks agree there and
// hardware trilinear sampling shows no seams. The directional opacity bricks hold, per face, the
// opacity of a cell of this level centred at the sample, composited from the same 8 cells
// (opacity.glsl).
#include "octree_common.glsl"
#extension GL_EXT_control_flow_attributes : require
layout(set = 1, binding = 0, rgba8) uniform writeonly image3D albedo_bricks;
layout(set = 1, binding = 1, rgba8) uniform writeonly image3D normal_bricks;
layout(set = 1, binding = 2, rgba8) uniform writeonly image3D emission_bricks;
// The directional opacity, its six faces side by side along x.
layout(set = 1, binding = 3, r8) uniform writeonly image3D opacity_bricks;
layout(local_size_x = VOXGI_OCTREE_LOCAL_SIZE) in;

// The nodes on the path from the root to node `node` at cell `cell` of level push.level:
// path[l] is its ancestor on level l (and the node itself from push.level on).
uint path[VOXGI_OCTREE_MAX_LEVELS];

void find_path(uint node, uvec3 cell) {
    uint at = 0u;
    [[unroll]] for (uint l = 0u; l < VOXGI_OCTREE_MAX_LEVELS; ++l) {
        if (l > 0u && l <= push.level) {
            uvec3 bit = (cell >> (push.level - l)) & 1u;
            at = (push.nodes.at[at] & ~VOXGI_NODE_FLAG) + (bit.x | (bit.y << 1u) | (bit.z << 2u));
        }
        path[l] = at;
    }
}

// The node of cell `neighbour` of push.level next to the node at `cell`, or INVALID_NODE where
// the octree has no such cell. The two cells share their ancestors down to the level above
// the highest coordinate bit in which they differ, so the walk starts there: one or two steps
// for most neighbours instead of push.level.
uint neighbour_node(ivec3 neighbour, uvec3 cell) {
    if (any(lessThan(neighbour, ivec3(0))) || any(greaterThanEqual(neighbour, ivec3(1 << push.level)))) {
        return INVALID_NODE;
    }
    uvec3 differing = uvec3(neighbour) ^ cell;
    int top = max(findMSB(differing.x), max(findMSB(differing.y), findMSB(differing.z)));
    uint shared_level = uint(int(push.level) - 1 - top);
    uint at = 0u;
    [[unroll]] for (uint l = 0u; l < VOXGI_OCTREE_MAX_LEVELS; ++l) {
        if (l == shared_level) {
            at = path[l];
        }
    }
    for (uint l = shared_level + 1u; l <= push.level; ++l) {
        uint first_child = push.nodes.at[at] & ~VOXGI_NODE_FLAG;
        if (first_child == 0u) {
            return INVALID_NODE;
        }
        uvec3 bit = (uvec3(neighbour) >> (push.level - l)) & 1u;
        at = first_child + (bit.x | (bit.y << 1u) | (bit.z << 2u));
    }
    return at;
}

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

    // The 27 samples read the 4^3 cells of the level below around this node: the children of
    // this node and of its 26 neighbours on its own level. Find each neighbour once (from the
    // ancestor it shares with this node), then each cell is one child word away; fetch each
    // cell once. The loops are unrolled so that every array index is a constant: the arrays
    // stay in registers rather than memory indexed per invocation.
    find_path(node, uvec3(cell));
    uint first_children[27];
    [[unroll]] for (int n = 0; n < 27; ++n) {
        ivec3 offset = ivec3(n % 3, (n / 3) % 3, n / 9) - 1;
        uint neighbour = offset == ivec3(0) ? node : neighbour_node(cell + offset, uvec3(cell));
        first_children[n] = neighbour == INVALID_NODE ? 0u : push.nodes.at[neighbour] & ~VOXGI_NODE_FLAG;
    }
    vec4 albedo_of[64];
    uvec2 opacity_of[64];
    vec4 emission_of[64];
    vec3 weighted_normal_of[64];
    [[unroll]] for (int i = 0; i < 64; ++i) {
        // Cell 2 * cell - 1 + (i & 3, i >> 2 & 3, i >> 4) of the level below: child `bit` of
        // the neighbour at `parent` (-1, 0 or 1 per axis).
        ivec3 child = ivec3(i & 3, (i >> 2) & 3, i >> 4) - 1;
        ivec3 parent = child >> 1;
        ivec3 bit = child & 1;
        uint first_child = first_children[(parent.x + 1) + 3 * (parent.y + 1) + 9 * (parent.z + 1)];
        uint around = first_child == 0u ? INVALID_NODE : first_child + uint(bit.x | (bit.y << 1) | (bit.z << 2));
        uvec4 value = around == INVALID_NODE ? uvec4(0u) : push.node_values.at[around];
        opacity_of[i] = around == INVALID_NODE ? uvec2(0u) : push.node_opacity.at[around];
        albedo_of[i] = unpackUnorm4x8(value.x);
        weighted_normal_of[i] = (unpackUnorm4x8(value.y).xyz * 2.0 - 1.0) * albedo_of[i].a;
        emission_of[i] = unpackUnorm4x8(value.z);
    }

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
        [[unroll]] for (uint face = 0u; face < VOXGI_OPACITY_FACES; ++face) {
            float children[8];
            [[unroll]] for (int j = 0; j < 8; ++j) {
                ivec3 c = sample_offset + ivec3(j & 1, (j >> 1) & 1, j >> 2);
                children[j] = unpack_opacity(opacity_of[c.x | (c.y << 2) | (c.z << 4)], face);
            }
            ivec3 texel = origin + sample_offset + ivec3(int(face * VOXGI_BRICK_POOL_WIDTH * VOXGI_BRICK_SIZE), 0, 0);
            imageStore(opacity_bricks, texel, vec4(filter_opacity(children, face)));
        }
    }
}
