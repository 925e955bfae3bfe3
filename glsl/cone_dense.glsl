// The dense grid's lookups for cone tracing: its lattice atlas in `voxel_texture`, of
// `cone_faces` faces, radiance and opacity or with `cone_opacity_only` opacity alone (see
// lattice_sample.glsl).
#include "lattice_sample.glsl"

vec4 sample_structure(vec3 p, uint level, uint leaf_level, vec3 direction) {
    return sample_lattice(voxel_texture, cone_faces, cone_opacity_only, p, level, leaf_level, direction);
}
