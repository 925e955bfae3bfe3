// The dense grid's lookups for cone tracing: its lattice atlas in `voxel_texture`, of
// `cone_faces` faces, radiance and opacity or with `cone_opacity_only` opacity alone (see
// lattice_sample.glsl).
#include "lattice_sample.glsl"

vec4 sample_structure(vec3 p, uint level, uint leaf_level, vec3 direction) {
    return sample_lattice(voxel_texture, cone_faces, cone_opacity_only, p, level, leaf_level, direction);
}

#ifdef VOXGI_CONE_OCCUPANCY_BINDING
// The grid's occupancy bits (VOXGI_OCCUPANCY_BITS_PER_WORD voxels along x per word), which the
// cone marches probe (cone.glsl).
layout(set = 0, binding = VOXGI_CONE_OCCUPANCY_BINDING, r32ui) uniform readonly uimage3D occupancy;

// Whether the voxel holding grid position p (inside the grid) is occupied.
bool leaf_occupied(vec3 p, uint leaf_level) {
    ivec3 voxel = ivec3(p);
    int bits = int(VOXGI_OCCUPANCY_BITS_PER_WORD);
    uint word = imageLoad(occupancy, ivec3(voxel.x / bits, voxel.yz)).x;
    return ((word >> uint(voxel.x % bits)) & 1u) != 0u;
}
#endif
