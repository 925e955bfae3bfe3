#version 450
// The hybrid voxelizer's first pass, one invocation per triangle of a split unit: sorts the
// triangles by their projected size into the large ones (their three indices, for the
// geometry-shader path's indirect draw), the shared ones and the small ones (their first index
// positions, for the compute paths' indirect dispatches; both in the unit's slice of one list,
// small from the front and shared from the back). Each subgroup compacts its triangles by a
// prefix sum over the three flags (ballot bit counts) and reserves its part of each list with
// one atomic add; the indirect counts are those reservations. Degenerate triangles join no list
// and are counted here. The classification uses the very values every path computes
// (setup_triangle on the `precise` grid positions), so each triangle is voxelized once.
#include "voxelize_common.glsl"
#extension GL_KHR_shader_subgroup_ballot : require

layout(local_size_x = VOXGI_VOXELIZE_GROUP_SIZE) in;

layout(set = 0, binding = 0) uniform Params { VoxelizeParams params; };
layout(set = 0, binding = 2) buffer Stats { VoxelizeStats stats; };

#include "voxelize_vertices.glsl"

const uint GROUP = VOXGI_VOXELIZE_GROUP_SIZE;
const uint NO_CLASS = 3u;

void main() {
    uint triangle = gl_GlobalInvocationID.x;
    uint first = push.first_index + 3u * triangle;
    uint side_class = NO_CLASS;
    if (triangle < push.triangle_count) {
        vec3 grid_position[3];
        vec3 normal[3];
        vec2 uv[3];
        for (uint i = 0u; i < 3u; ++i) {
            grid_position[i] = to_grid(vertex_position(draw_vertex(first + i)));
            // Only the projected box decides; normals and uvs do not enter the split.
            normal[i] = vec3(0.0);
            uv[i] = vec2(0.0);
        }
        VoxelTriangle t;
        if (setup_triangle(grid_position, normal, uv, t)) {
            side_class = split_class(t);
        } else {
            atomicAdd(stats.zero_area_triangles, 1u);
        }
    }
    // Compaction: within a subgroup the exclusive count of the set flags below an invocation
    // is its slot (a prefix sum by ballot); one invocation reserves the subgroup's part of each
    // list with one atomic add. No barrier: every invocation of the subgroup is still active.
    uvec4 large_ballot = subgroupBallot(side_class == SPLIT_LARGE);
    uvec4 shared_ballot = subgroupBallot(side_class == SPLIT_SHARED);
    uvec4 small_ballot = subgroupBallot(side_class == SPLIT_SMALL);
    uint large_total = subgroupBallotBitCount(large_ballot);
    uint shared_total = subgroupBallotBitCount(shared_ballot);
    uint small_total = subgroupBallotBitCount(small_ballot);
    uint large_base = 0u;
    uint shared_base = 0u;
    uint small_base = 0u;
    if (subgroupElect()) {
        if (large_total > 0u) {
            large_base = atomicAdd(push.split_unit.large_index_count, 3u * large_total) / 3u;
        }
        if (shared_total > 0u) {
            shared_base = atomicAdd(push.split_unit.shared_count, shared_total);
            uint invocations = (shared_base + shared_total) * VOXGI_SHARED_LANES;
            atomicMax(push.split_unit.shared_groups, (invocations + GROUP - 1u) / GROUP);
        }
        if (small_total > 0u) {
            small_base = atomicAdd(push.split_unit.small_count, small_total);
            atomicMax(push.split_unit.small_groups, (small_base + small_total + GROUP - 1u) / GROUP);
        }
    }
    large_base = subgroupBroadcastFirst(large_base);
    shared_base = subgroupBroadcastFirst(shared_base);
    small_base = subgroupBroadcastFirst(small_base);
    if (side_class == SPLIT_LARGE) {
        uint at = push.split_unit.large_first_index + 3u * (large_base + subgroupBallotExclusiveBitCount(large_ballot));
        for (uint i = 0u; i < 3u; ++i) {
            push.split_unit.large_indices.at[at + i] = imageLoad(index_texels, int(first + i)).x;
        }
    } else if (side_class == SPLIT_SHARED) {
        uint slot = shared_base + subgroupBallotExclusiveBitCount(shared_ballot);
        push.split_unit.compute_triangles.at[push.split_unit.slice_length - 1u - slot] = first;
    } else if (side_class == SPLIT_SMALL) {
        push.split_unit.compute_triangles.at[small_base + subgroupBallotExclusiveBitCount(small_ballot)] = first;
    }
}
