#version 450
// The hybrid voxelizer's first pass, one invocation per triangle of a split unit: sorts the
// triangles by their projected size and voxelizes the small ones on the spot; the large ones
// (their three indices, for the geometry-shader path's indirect draw) and the shared ones
// (their first index positions, for voxelize_shared.comp's indirect dispatch) it lists. Each
// subgroup compacts its triangles by a prefix sum over the flags (ballot bit counts) and
// reserves its part of each list with one atomic add; the indirect counts are those
// reservations. Degenerate triangles join no list and are counted here. The classification
// uses the very values every path computes (setup_triangle on the `precise` grid positions),
// so each triangle is voxelized once. A small triangle is at most MAX_COMPUTED_SIDE columns
// wide (src/gpu_constants.rs; the host refuses wider splits), so its one invocation walks its
// whole box without tiles.
#include "voxelize_common.glsl"
#include "voxelize_surface.glsl"
#include "voxelize_vertices.glsl"
#extension GL_KHR_shader_subgroup_ballot : require

layout(local_size_x = VOXGI_VOXELIZE_GROUP_SIZE) in;

const uint GROUP = VOXGI_VOXELIZE_GROUP_SIZE;
const uint NO_CLASS = 3u;

void main() {
    uint triangle = gl_GlobalInvocationID.x;
    uint first = push.first_index + 3u * triangle;
    uint side_class = NO_CLASS;
    VoxelTriangle t;
    if (triangle < push.triangle_count) {
        if (load_triangle(first, t)) {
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
    uint large_total = subgroupBallotBitCount(large_ballot);
    uint shared_total = subgroupBallotBitCount(shared_ballot);
    uint small_total = subgroupBallotBitCount(subgroupBallot(side_class == SPLIT_SMALL));
    uint large_base = 0u;
    uint shared_base = 0u;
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
            atomicAdd(push.split_unit.small_count, small_total);
        }
    }
    large_base = subgroupBroadcastFirst(large_base);
    shared_base = subgroupBroadcastFirst(shared_base);
    if (side_class == SPLIT_LARGE) {
        uint at = push.split_unit.large_first_index + 3u * (large_base + subgroupBallotExclusiveBitCount(large_ballot));
        for (uint i = 0u; i < 3u; ++i) {
            push.split_unit.large_indices.at[at + i] = imageLoad(index_texels, int(first + i)).x;
        }
    } else if (side_class == SPLIT_SHARED) {
        push.split_unit.shared_triangles.at[shared_base + subgroupBallotExclusiveBitCount(shared_ballot)] = first;
    } else if (side_class == SPLIT_SMALL) {
        ivec2 lo, hi;
        column_range(t, lo, hi);
        voxelize_columns(t, draw_material(), lo, hi, 0, 1);
    }
}
