// The dense grid's lookups for cone tracing: one trilinear fetch in `voxel_texture`, a lattice
// atlas (dense_lattice.glsl) of `cone_faces` faces (1: isotropic, 6: anisotropic, see
// opacity.glsl) holding radiance and opacity, or with `cone_opacity_only` the directional
// opacity alone (in red). An anisotropic lookup combines the three faces the direction travels
// along (combine_faces).
#include "dense_lattice.glsl"
#include "opacity.glsl"
#include "lattice_fringe.glsl"

vec4 sample_structure(vec3 p, uint level, uint leaf_level, vec3 direction) {
    float spacing = float(1u << (leaf_level - level - 1u));
    float falloff = outside_falloff(p, spacing, float(1u << leaf_level));
    if (falloff <= 0.0) {
        return vec4(0.0);
    }
    float last = float(lattice_points(level) - 1);
    vec3 lattice = clamp(p / spacing, vec3(0.0), vec3(last)) + 0.5;
    vec3 size = vec3(textureSize(voxel_texture, 0));
    vec4 value = vec4(0.0);
    if (cone_faces <= 1u) {
        value = textureLod(voxel_texture, (vec3(lattice_origin(0u, level, leaf_level)) + lattice) / size, 0.0);
    } else {
        uvec3 face = uvec3(0u, 2u, 4u) + uvec3(lessThan(direction, vec3(0.0)));
        vec4 faces[3];
        for (int axis = 0; axis < 3; ++axis) {
            vec3 at = vec3(lattice_origin(face[axis], level, leaf_level)) + lattice;
            vec4 texel_value = textureLod(voxel_texture, at / size, 0.0);
            faces[axis] = cone_opacity_only ? vec4(0.0, 0.0, 0.0, texel_value.r) : texel_value;
        }
        return falloff * combine_faces(faces, direction * direction);
    }
    return falloff * (cone_opacity_only ? vec4(0.0, 0.0, 0.0, value.r) : value);
}
