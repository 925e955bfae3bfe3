#version 450
// The triangle-parallel compute path: one invocation per triangle (x) and tile of
// VOXGI_VOXELIZE_TILE^2 pixel columns of its projected box (y, z; tiles past a triangle's box
// return at once). Alone, it takes every triangle of a draw and the host dispatches enough tiles
// for the draw's largest one; in the hybrid split it takes the small triangles that
// triangle_split.comp listed, dispatched indirectly (the mid-sized ones go to
// voxelize_shared.comp). It sets the triangle up as the geometry shader does and visits its
// tile's columns with the same exact tests and writes as the geometry-shader path's fragments
// (voxelize_surface.glsl). No rasteriser, so small triangles
// cost a few columns, not a raster setup and a block of helper fragments each.
#include "voxelize_common.glsl"
#include "voxelize_surface.glsl"
#include "voxelize_vertices.glsl"

layout(local_size_x = VOXGI_VOXELIZE_GROUP_SIZE) in;

void main() {
    uint triangle = gl_GlobalInvocationID.x;  // within the draw, or the unit's small list
    uint first;
    if (push.split_side > 0u) {
        if (triangle >= push.split_unit.small_count) {
            return;
        }
        first = push.split_unit.compute_triangles.at[triangle];
    } else {
        if (triangle >= push.triangle_count) {
            return;
        }
        first = push.first_index + 3u * triangle;
    }
    VoxelTriangle t;
    if (!load_triangle(first, t)) {
        // Once per triangle, not per tile; in the hybrid split the split pass counts them.
        if (gl_GlobalInvocationID.yz == uvec2(0u) && push.split_side == 0u) {
            atomicAdd(stats.zero_area_triangles, 1u);
        }
        return;
    }
    // This invocation's tile of the pixel columns that touch the box.
    ivec2 lo, hi;
    column_range(t, lo, hi);
    ivec2 first_column = lo + ivec2(gl_GlobalInvocationID.yz) * int(VOXGI_VOXELIZE_TILE);
    if (any(greaterThan(first_column, hi))) {
        return;
    }
    ivec2 last_column = min(hi, first_column + int(VOXGI_VOXELIZE_TILE) - 1);
    VoxelMaterial material = draw_material();
    int width = last_column.x - first_column.x + 1;
    voxelize_columns(t, material, first_column, width, width * (last_column.y - first_column.y + 1), 0, 1);
}
