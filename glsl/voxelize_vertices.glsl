// The scene's vertices and indices as the compute passes of the voxelizer read them: through
// texel buffers, which llvmpipe loads without the loop over the lanes that an addressed load
// costs it for every float (see device_arrays.glsl). A vertex is VOXGI_VERTEX_FLOATS floats,
// two RGBA32F texels: position and normal.x, then normal.yz and uv.
#ifndef VOXGI_VOXELIZE_VERTICES
#define VOXGI_VOXELIZE_VERTICES

layout(set = 0, binding = 6, rgba32f) uniform readonly imageBuffer vertex_texels;
layout(set = 0, binding = 7, r32ui) uniform readonly uimageBuffer index_texels;

const int TEXELS_PER_VERTEX = int(VOXGI_VERTEX_FLOATS) / 4;

// The vertex that index position `at` of the current draw names.
uint draw_vertex(uint at) {
    return uint(int(imageLoad(index_texels, int(at)).x) + push.vertex_offset);
}

vec3 vertex_position(uint vertex) {
    return imageLoad(vertex_texels, int(vertex) * TEXELS_PER_VERTEX).xyz;
}

// Position, normal and uv of `vertex`.
void load_vertex(uint vertex, out vec3 position, out vec3 normal, out vec2 uv) {
    vec4 first = imageLoad(vertex_texels, int(vertex) * TEXELS_PER_VERTEX);
    vec4 second = imageLoad(vertex_texels, int(vertex) * TEXELS_PER_VERTEX + 1);
    position = first.xyz;
    normal = vec3(first.w, second.xy);
    uv = second.zw;
}

// The triangle at index position `first` of the current draw, set up in the grid as the
// geometry shader sets it up; false for one of zero area (setup_triangle).
bool load_triangle(uint first, out VoxelTriangle t) {
    mat3 normal_to_world = mat3(push.normal_to_world[0].xyz, push.normal_to_world[1].xyz,
                                push.normal_to_world[2].xyz);
    vec3 grid_position[3];
    vec3 normal[3];
    vec2 uv[3];
    for (uint i = 0u; i < 3u; ++i) {
        vec3 position, model_normal;
        load_vertex(draw_vertex(first + i), position, model_normal, uv[i]);
        grid_position[i] = to_grid(position);
        normal[i] = normal_to_world * model_normal;
    }
    return setup_triangle(grid_position, normal, uv, t);
}

// The pixel squares [x, x + 1]² within the grid that touch `t`'s projected box: lo to hi.
void column_range(VoxelTriangle t, out ivec2 lo, out ivec2 hi) {
    ivec2 grid_last = ivec2(int(params.resolution) - 1);
    lo = clamp(ivec2(ceil(t.bounds.xy - 1.0)), ivec2(0), grid_last);
    hi = clamp(ivec2(floor(t.bounds.zw)), ivec2(0), grid_last);
}

#endif
