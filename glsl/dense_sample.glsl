// The dense grid's side of the one sampling interface (octree_sample.glsl is the other): lookups
// in a dense pyramid (dense_mips.comp's albedo, or a radiance pyramid), sampled with linear
// filtering and a transparent black border so that cells outside the grid count as empty.

// The pyramid's value (premultiplied by opacity) and opacity at grid position p (leaf-voxel
// units), filtered at `level`: trilinear interpolation of the level's corner lattice, whose
// values are the means of the 8 cells of the level below meeting at each corner. Here: each
// corner value is one hardware fetch of the finer level's mip exactly at the corner, blended
// in the shader. The pyramid's mip 0 holds level `finest_level`.
vec4 sample_pyramid(sampler3D pyramid, vec3 p, uint level, uint leaf_level, uint finest_level) {
    float spacing = float(1u << (leaf_level - level)) * 0.5;  // corner lattice spacing
    float finer_size = float(1u << (level + 1u));
    vec3 lattice = p / spacing;
    vec3 base = floor(lattice);
    vec3 f = lattice - base;
    vec4 value = vec4(0.0);
    for (int j = 0; j < 8; ++j) {
        vec3 corner = base + vec3(j & 1, (j >> 1) & 1, j >> 2);
        vec3 weight = mix(1.0 - f, f, vec3(j & 1, (j >> 1) & 1, j >> 2));
        // Corner c of the finer level's cells sits at texture coordinate c / size, where the
        // linear filter weighs the 8 cells around it equally.
        vec4 corner_value = textureLod(pyramid, corner / finer_size, float(finest_level - level - 1u));
        value += weight.x * weight.y * weight.z * corner_value;
    }
    return value;
}

// A lookup in a pyramid whose mip 0 holds the leaves.
vec4 sample_voxels(sampler3D pyramid, vec3 p, uint level, uint leaf_level) {
    return sample_pyramid(pyramid, p, level, leaf_level, leaf_level);
}
