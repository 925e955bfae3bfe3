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

#endif
