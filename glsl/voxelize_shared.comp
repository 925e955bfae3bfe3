#version 450
// The hybrid split's mid-sized triangles: VOXGI_SHARED_LANES consecutive invocations share one
// triangle of those triangle_split.comp listed, each visiting every VOXGI_SHARED_LANES-th pixel
// column of its box in row order, with the same setup, exact tests and writes as every compute
// path (voxelize_surface.glsl). One invocation per triangle would keep a vector's lanes waiting
// on its largest triangle; shared, a vector walks one box.
#include "voxelize_common.glsl"
#include "voxelize_surface.glsl"
#include "voxelize_vertices.glsl"

layout(local_size_x = VOXGI_VOXELIZE_GROUP_SIZE) in;

void main() {
    uint shared_triangle = gl_GlobalInvocationID.x / VOXGI_SHARED_LANES;
    int lane = int(gl_GlobalInvocationID.x % VOXGI_SHARED_LANES);
    if (shared_triangle >= push.split_unit.shared_count) {
        return;
    }
    uint first = push.split_unit.shared_triangles.at[shared_triangle];
    VoxelTriangle t;
    if (!load_triangle(first, t)) {
        return;  // never listed by the split, which counts them
    }
    ivec2 lo, hi;
    column_range(t, lo, hi);
    voxelize_columns(t, draw_material(), lo, hi, lane, int(VOXGI_SHARED_LANES));
}
