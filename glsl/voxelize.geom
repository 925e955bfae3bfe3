#version 450
// Chooses each triangle's dominant axis, projects it orthographically onto that grid plane and
// enlarges it so that every pixel whose square touches the triangle gets a fragment.
#include "voxelize_common.glsl"

layout(triangles) in;
layout(triangle_strip, max_vertices = 4) out;

layout(location = 0) in vec3 v_grid_position[];
layout(location = 1) in vec3 v_normal[];
layout(location = 2) in vec2 v_uv[];

layout(location = 0) flat out vec3 g_position[3];  // axis frame, grid units
layout(location = 3) flat out vec3 g_normal[3];    // world frame
layout(location = 6) flat out vec2 g_uv[3];
layout(location = 9) flat out vec4 g_bounds;       // projected triangle's box: min.xy, max.xy
layout(location = 10) flat out uint g_axis;
layout(location = 11) flat out float g_uv_area_per_grid_area;
layout(location = 12) flat out vec4 g_base_color;  // the draw's material (VoxelMaterial)
layout(location = 13) flat out vec4 g_emissive_cutoff;
layout(location = 14) flat out uint g_alpha_mode;

layout(set = 0, binding = 0) uniform Params { VoxelizeParams params; };
layout(set = 0, binding = 2) buffer Stats { VoxelizeStats stats; };

// Extra outward offset of each edge, in pixels, beyond the half-pixel support: it covers the
// rasteriser's sub-pixel snapping so that a pixel whose square only touches the triangle still
// gets its fragment. Surplus fragments are rejected by the exact test in the fragment shader.
const float ENLARGE_EPSILON_PX = 1.0 / 64.0;
// An enlarged vertex that moves further than this (near-parallel edges make the offset lines'
// intersection ill-conditioned) is replaced by rasterising the triangle's bounding box.
const float ENLARGE_SPIKE_LIMIT_PX = 4096.0;

// Output values are undefined after EmitVertex, so every vertex writes them all again.
VoxelTriangle triangle;
VoxelMaterial material;

void emit(vec2 pixel_position) {
    g_position = triangle.position;
    g_normal = triangle.normal;
    g_uv = triangle.uv;
    g_bounds = triangle.bounds;
    g_axis = triangle.axis;
    g_uv_area_per_grid_area = triangle.uv_area_per_grid_area;
    g_base_color = material.base_color;
    g_emissive_cutoff = vec4(material.emissive, material.alpha_cutoff);
    g_alpha_mode = material.alpha_mode;
    float scale = 2.0 / float(params.resolution);
    gl_Position = vec4(pixel_position * scale - 1.0, 0.5, 1.0);
    EmitVertex();
}

void main() {
    VoxelTriangle t;
    if (!setup_triangle(v_grid_position, v_normal, v_uv, t)) {
        atomicAdd(stats.zero_area_triangles, 1u);
        return;
    }
    triangle = t;
    material = draw_material();
    vec2 q[3] = vec2[3](t.position[0].xy, t.position[1].xy, t.position[2].xy);
    vec2 lo = t.bounds.xy;
    vec2 hi = t.bounds.zw;

    float orientation = cross2(q[1] - q[0], q[2] - q[0]) >= 0.0 ? 1.0 : -1.0;
    vec2 edge_normal[3];
    float edge_offset[3];
    for (int i = 0; i < 3; ++i) {
        vec2 e = q[(i + 1) % 3] - q[i];
        edge_normal[i] = orientation * vec2(e.y, -e.x);  // outward
        edge_offset[i] = 0.5 * (abs(edge_normal[i].x) + abs(edge_normal[i].y))
                       + ENLARGE_EPSILON_PX * length(edge_normal[i]);
    }
    vec2 enlarged[3];
    bool well_conditioned = true;
    for (int i = 0; i < 3; ++i) {
        // Vertex i moves to where the offset lines of its two edges meet.
        vec2 na = edge_normal[(i + 2) % 3];
        vec2 nb = edge_normal[i];
        float ra = edge_offset[(i + 2) % 3];
        float rb = edge_offset[i];
        float det = cross2(na, nb);
        vec2 d = vec2(ra * nb.y - rb * na.y, na.x * rb - nb.x * ra) / det;
        well_conditioned = well_conditioned && all(not(isnan(d))) && all(not(isinf(d)))
                        && length(d) <= ENLARGE_SPIKE_LIMIT_PX;
        enlarged[i] = q[i] + d;
    }
    if (well_conditioned) {
        emit(enlarged[0]);
        emit(enlarged[1]);
        emit(enlarged[2]);
    } else {
        atomicAdd(stats.enlargement_fallbacks, 1u);
        float margin = 0.5 + ENLARGE_EPSILON_PX;
        emit(vec2(lo.x - margin, lo.y - margin));
        emit(vec2(hi.x + margin, lo.y - margin));
        emit(vec2(lo.x - margin, hi.y + margin));
        emit(vec2(hi.x + margin, hi.y + margin));
    }
    EndPrimitive();
}
