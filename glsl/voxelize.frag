#version 450
// The geometry-shader path's fragments: each is one pixel column of the enlarged triangle
// (see voxelize_surface.glsl).
#include "voxelize_common.glsl"

layout(location = 0) flat in vec3 g_position[3];
layout(location = 3) flat in vec3 g_normal[3];
layout(location = 6) flat in vec2 g_uv[3];
layout(location = 9) flat in vec4 g_bounds;
layout(location = 10) flat in uint g_axis;
layout(location = 11) flat in float g_uv_area_per_grid_area;
layout(location = 12) flat in vec4 g_base_color;
layout(location = 13) flat in vec4 g_emissive_cutoff;
layout(location = 14) flat in uint g_alpha_mode;

#include "voxelize_surface.glsl"

void main() {
    VoxelTriangle t = VoxelTriangle(g_position, g_normal, g_uv, g_bounds, g_axis, g_uv_area_per_grid_area);
    VoxelMaterial material = VoxelMaterial(g_base_color, g_emissive_cutoff.xyz, g_emissive_cutoff.w, g_alpha_mode);
    voxelize_column(t, material, floor(gl_FragCoord.xy));
}
