#version 450
// The triangle-parallel compute path (VoxelPath::Compute): one invocation per triangle of a
// draw (x) and tile of VOXGI_VOXELIZE_TILE^2 pixel columns of its projected box (y, z; the host
// dispatches enough tiles for the draw's largest triangle, and tiles past a triangle's box
// return at once). It sets the triangle up as the geometry shader does and visits its tile's
// columns with the same exact tests and writes as the geometry-shader path's fragments
// (voxelize_surface.glsl). No rasteriser, so small triangles cost a few columns, not a raster
// setup and a block of helper fragments each. (The hybrid split voxelizes its small triangles
// in triangle_split.comp and its mid-sized ones in voxelize_shared.comp.)
#include "voxelize_common.glsl"
#include "voxelize_surface.glsl"
#include "voxelize_vertices.glsl"

layout(local_size_x = VOXGI_VOXELIZE_GROUP_SIZE) in;

void main() {
    uint triangle = gl_GlobalInvocationID.x;
    if (triangle >= push.triangle_count) {
        return;
    }
    uint first = push.first_index + 3u * triangle;
    VoxelTriangle t;
    if (!load_triangle(first, t)) {
        // Once per triangle, not per tile.
        if (gl_GlobalInvocationID.yz == uvec2(0u)) {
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
    voxelize_columns(t, draw_material(), first_column, last_column, 0, 1);
}
