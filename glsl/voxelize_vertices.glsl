// The scene's vertices and indices as the compute passes of the voxelizer read them, by device
// address (glsl/voxelize_common.glsl's VoxelizeParams; `params` must be declared first).
#ifndef VOXGI_VOXELIZE_VERTICES
#define VOXGI_VOXELIZE_VERTICES

vec3 vertex_vec3(uint base) {
    return vec3(params.vertices.at[base], params.vertices.at[base + 1u], params.vertices.at[base + 2u]);
}

// The first float of the vertex that index position `at` of the current draw names.
uint vertex_base(uint at) {
    return uint(int(params.indices.at[at]) + push.vertex_offset) * VOXGI_VERTEX_FLOATS;
}

#endif
