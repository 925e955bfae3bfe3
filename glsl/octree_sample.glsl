// The octree's side of the one sampling interface (dense_sample.glsl is the other): filtered
// lookups in a brick image (albedo, radiance, ...) of the brick pool, for passes that include
// octree_nodes.glsl. The sampler filters linearly and clamps.

// Where grid position p (leaf-voxel units) falls in the brick of its node at `level`
// (0 = root .. leaf_level - 1), in texels of the brick image; false where the octree left the
// region unsubdivided (empty).
bool brick_texel(vec3 p, uint level, uint leaf_level, out vec3 texel) {
    float cell_size = float(1u << (leaf_level - level));
    int cells = 1 << level;
    ivec3 cell = clamp(ivec3(floor(p / cell_size)), ivec3(0), ivec3(cells - 1));
    uint node = find_cell(uvec3(cell), level);
    vec3 local = clamp(p / cell_size - vec3(cell), 0.0, 1.0);
    texel = vec3(brick_origin(node)) + 0.5 + local * float(VOXGI_BRICK_SIZE - 1u);
    return node != INVALID_NODE;
}

// The brick image's value (premultiplied by opacity) and opacity at grid position p, filtered
// at `level`: trilinear interpolation of the level's corner lattice, whose values are the
// means of the 8 cells of the level below meeting at each corner. Here: one hardware-trilinear
// fetch inside the brick of the level's node containing p.
vec4 sample_voxels(sampler3D bricks, vec3 p, uint level, uint leaf_level) {
    vec3 texel;
    if (!brick_texel(p, level, leaf_level, texel)) {
        return vec4(0.0);
    }
    return textureLod(bricks, texel / vec3(textureSize(bricks, 0)), 0.0);
}
