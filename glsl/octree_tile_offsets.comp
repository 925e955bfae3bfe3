#version 450
// Between flag and allocate on level `push.level`: turns each workgroup's count of flagged nodes
// into the first tile its nodes take (the tiles taken so far plus the counts of the workgroups
// before it), and adds the level's flagged nodes to the tile count. One workgroup: each
// invocation sums a run of the counts, the runs' sums are scanned in shared memory, and each
// invocation then writes its run's offsets.
#define VOXGI_OCTREE_GROUP_TILES 1
#include "octree_common.glsl"
layout(local_size_x = VOXGI_TILE_SCAN_LOCAL_SIZE) in;

shared uint run_sums[VOXGI_TILE_SCAN_LOCAL_SIZE];

void main() {
    uint lane = gl_LocalInvocationIndex;
    uint groups = state.level_dispatch[push.level].x;
    uint run_length = (groups + VOXGI_TILE_SCAN_LOCAL_SIZE - 1) / VOXGI_TILE_SCAN_LOCAL_SIZE;
    uint first = min(lane * run_length, groups);
    uint end = min(first + run_length, groups);
    uint tiles_before_level = state.tile_count;
    uint sum = 0u;
    for (uint group = first; group < end; ++group) {
        sum += group_tiles[group];
    }
    run_sums[lane] = sum;
    barrier();
    // Inclusive scan of the runs' sums (Hillis and Steele).
    for (uint stride = 1u; stride < VOXGI_TILE_SCAN_LOCAL_SIZE; stride *= 2u) {
        uint earlier = lane >= stride ? run_sums[lane - stride] : 0u;
        barrier();
        run_sums[lane] += earlier;
        barrier();
    }
    uint offset = tiles_before_level + run_sums[lane] - sum;
    for (uint group = first; group < end; ++group) {
        uint count = group_tiles[group];
        group_tiles[group] = offset;
        offset += count;
    }
    if (lane == VOXGI_TILE_SCAN_LOCAL_SIZE - 1) {
        state.tile_count = tiles_before_level + run_sums[lane];
    }
}
