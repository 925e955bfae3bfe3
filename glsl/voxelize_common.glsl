// Interface shared by the voxelization stages. Every struct here has a #[repr(C)] twin in
// src/passes/voxelize.rs; tests/shaders.rs compares their offsets through SPIR-V reflection.
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_shader_explicit_arithmetic_types_int64 : require
#extension GL_EXT_shader_atomic_int64 : require
#define VOXGI_INT64
#include "constants.glsl"
#include "voxel_types.glsl"
#include "device_arrays.glsl"
#include "material.glsl"

// What a pipeline is specialized for (`Specialization` in src/passes/voxelize.rs): a grid's
// coverage mode, output and accumulated attributes are constants of its pipelines, not
// parameters, because llvmpipe runs every branch a shader has, taken or not: tested at run
// time, every column paid for every output's code (half of each path's time on Sponza).
layout(constant_id = 0) const uint VOXELIZE_MODE = VOXGI_MODE_CONSERVATIVE;  // or VOXGI_MODE_THIN
layout(constant_id = 1) const uint VOXELIZE_ATTRIBUTES = 0u;  // VOXGI_ATTRIBUTE_* bits accumulated
layout(constant_id = 2) const uint VOXELIZE_OUTPUT = VOXGI_OUTPUT_DENSE;  // a VOXGI_OUTPUT_* kind

struct VoxelizeParams {
    uint resolution;       // voxels along each axis of the cubic grid
    float emission_scale;  // emission is stored relative to this (the scene's brightest emitter)
    uint fragment_capacity;  // records the fragment list holds; later ones are only counted
    uint pad0;
    FragmentArray fragments; // the fragment list (VOXGI_OUTPUT_FRAGMENTS only)
    // VOXGI_OUTPUT_DENSE: the sums of the accumulated attributes, three 32-bit words each per
    // voxel (dense_sums.glsl): albedo and normal side by side in one record, emission apart.
    UintArray surface_sums;
    UintArray emission_sums;
};

// One unit of the hybrid split (a draw, or a slice of one past a dispatch's limit): the
// indirect draw of its large triangles, the indirect dispatch of its shared ones, and the lists
// they read. The host writes every field but the counts before each voxelization;
// glsl/triangle_split.comp fills the lists and grows the counts. Twin of `SplitUnit` in
// src/passes/triangle_split.rs.
layout(buffer_reference, std430, buffer_reference_align = 8) buffer SplitUnit {
    uint large_index_count;   // VkDrawIndexedIndirectCommand: three per large triangle
    uint instance_count;
    uint large_first_index;   // where the unit's slice of the large list starts
    int vertex_offset;
    uint first_instance;
    uint shared_groups;       // VkDispatchIndirectCommand: workgroups of shared triangles
    uint shared_groups_y;     // 1
    uint shared_groups_z;     // 1
    uint small_count;         // small triangles (voxelized by the split itself)
    uint shared_count;        // shared triangles
    WritableIndexArray shared_triangles;  // the unit's slice: each shared triangle's first index
    WritableIndexArray large_indices;     // the whole large list (bound as the index buffer)
};

// Where the hybrid split sends a triangle.
const uint SPLIT_SMALL = 0u;   // one compute invocation, in the split pass itself
const uint SPLIT_SHARED = 1u;  // VOXGI_SHARED_LANES compute invocations
const uint SPLIT_LARGE = 2u;   // the geometry-shader path

layout(push_constant) uniform VoxelizePush {
    vec4 model_to_grid[3];    // rows of the affine node transform followed by world-to-grid
    vec4 normal_to_world[3];  // columns of the inverse-transpose of the node transform
    uint material_index;
    uint first_index;      // compute and split passes: the draw's (or its unit's) first index,
                           // triangles; every pass: its vertex offset
    uint triangle_count;
    int vertex_offset;
    uint split_side;       // hybrid split pass: triangles whose projected box is wider than this
                           // many columns are the geometry shader's, the rest compute's
    uint shared_side;      // hybrid split pass: of compute's triangles, those wider than this
                           // many columns are shared among VOXGI_SHARED_LANES invocations
    SplitUnit split_unit;  // hybrid split and shared passes: the unit recorded
} push;

layout(set = 0, binding = 1) readonly buffer Materials { GpuMaterial materials[]; };

// What voxelization needs of the draw's material. Loaded once per triangle (the geometry
// shader passes it on flat, the compute path before its column loop), not once per column:
// llvmpipe loads storage buffers lane by lane, and the per-column load was a tenth of both
// paths' time on Sponza.
struct VoxelMaterial {
    vec4 base_color;
    vec3 emissive;
    float alpha_cutoff;
    uint alpha_mode;
};

VoxelMaterial draw_material() {
    GpuMaterial m = materials[push.material_index];
    return VoxelMaterial(m.base_color, m.emissive.rgb, m.alpha_cutoff, m.alpha_mode);
}

// A model-space position in grid units. `precise`: both paths must compute the very same
// value, so that they agree on every voxel and, in the hybrid split, on every triangle's side.
vec3 to_grid(vec3 p) {
    precise vec3 q = vec3(dot(push.model_to_grid[0], vec4(p, 1.0)), dot(push.model_to_grid[1], vec4(p, 1.0)),
                          dot(push.model_to_grid[2], vec4(p, 1.0)));
    return q;
}

// The projection frame of a dominant axis: xy is the rasterised plane, z the depth.
vec3 to_axis_frame(vec3 p, uint axis) {
    return axis == 0u ? p.yzx : (axis == 1u ? p.zxy : p);
}

ivec3 from_axis_frame(ivec3 p, uint axis) {
    return axis == 0u ? p.zxy : (axis == 1u ? p.yzx : p);
}

vec3 from_axis_frame(vec3 p, uint axis) {
    return axis == 0u ? p.zxy : (axis == 1u ? p.yzx : p);
}

// A triangle ready to voxelize: in its dominant axis's frame, grid units.
struct VoxelTriangle {
    vec3 position[3];   // axis frame: xy the projected plane, z the depth
    vec3 normal[3];     // world frame
    vec2 uv[3];
    vec4 bounds;        // projected triangle's box: min.xy, max.xy
    uint axis;          // the dominant axis (0 x, 1 y, 2 z)
    float uv_area_per_grid_area;
};

float cross2(vec2 a, vec2 b) {
    return a.x * b.y - a.y * b.x;
}

// Chooses the dominant axis of a triangle given in grid units and projects it; false for a
// triangle of zero or non-finite area (which both paths drop and count).
bool setup_triangle(vec3 grid_position[3], vec3 normal[3], vec2 uv[3], out VoxelTriangle t) {
    vec3 n = cross(grid_position[1] - grid_position[0], grid_position[2] - grid_position[0]);
    float n2 = dot(n, n);
    // Written as a negated comparison so that a NaN normal is dropped too.
    if (!(n2 > 0.0) || isinf(n2)) {
        return false;
    }
    // Largest |n| component; ties go to the lower axis index so the choice is deterministic.
    vec3 an = abs(n);
    t.axis = (an.x >= an.y && an.x >= an.z) ? 0u : (an.y >= an.z ? 1u : 2u);
    for (int i = 0; i < 3; ++i) {
        t.position[i] = to_axis_frame(grid_position[i], t.axis);
        t.normal[i] = normal[i];
        t.uv[i] = uv[i];
    }
    vec2 q0 = t.position[0].xy, q1 = t.position[1].xy, q2 = t.position[2].xy;
    t.bounds = vec4(min(q0, min(q1, q2)), max(q0, max(q1, q2)));
    t.uv_area_per_grid_area = abs(cross2(uv[1] - uv[0], uv[2] - uv[0])) / sqrt(n2);
    return true;
}

// The hybrid split's decision (triangle_split.comp) by the widest side of `t`'s projected box:
// wider than push.split_side columns, the geometry shader's; else wider than push.shared_side,
// shared among lanes; else one invocation's.
uint split_class(VoxelTriangle t) {
    vec2 side = t.bounds.zw - t.bounds.xy;
    float widest = max(side.x, side.y);
    return widest > float(push.split_side) ? SPLIT_LARGE
                                           : (widest > float(push.shared_side) ? SPLIT_SHARED : SPLIT_SMALL);
}
