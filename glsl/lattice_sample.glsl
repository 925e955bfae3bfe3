// A lookup in a dense lattice atlas (dense_lattice.glsl) of `faces` faces (1: isotropic, 6:
// anisotropic, see opacity.glsl; 7: with the lit-side lobe, lobe_share) holding premultiplied
// radiance and opacity, or with
// `opacity_only` the directional opacity alone (in red; VOXGI_OPACITY_AXES faces, one per axis):
// one trilinear fetch per face, the three faces the direction travels along combined
// (combine_faces). Shared by the dense structure
// (cone_dense.glsl) and the dynamic objects' voxels (traced.glsl).
#ifndef VOXGI_LATTICE_SAMPLE
#define VOXGI_LATTICE_SAMPLE

#include "dense_lattice.glsl"
#include "opacity.glsl"
#include "lattice_fringe.glsl"

vec4 sample_lattice(sampler3D lattice, uint faces, bool opacity_only, vec3 p, uint level, uint leaf_level,
                    vec3 direction) {
    float spacing = float(1u << (leaf_level - level - 1u));
    float falloff = outside_falloff(p, spacing, float(1u << leaf_level));
    if (falloff <= 0.0) {
        return vec4(0.0);
    }
    float last = float(lattice_points(level) - 1);
    vec3 at_level = clamp(p / spacing, vec3(0.0), vec3(last)) + 0.5;
    vec3 size = vec3(textureSize(lattice, 0));
    if (faces <= 1u) {
        vec4 value = textureLod(lattice, (vec3(lattice_origin(0u, level, leaf_level)) + at_level) / size, 0.0);
        return falloff * (opacity_only ? vec4(0.0, 0.0, 0.0, value.r) : value);
    }
    // Per axis, or the three of the six faces the direction travels along.
    uvec3 face = faces == VOXGI_OPACITY_AXES ? uvec3(0u, 1u, 2u)
                                             : uvec3(0u, 2u, 4u) + uvec3(lessThan(direction, vec3(0.0)));
    vec4 values[3];
    for (int axis = 0; axis < 3; ++axis) {
        vec3 at = vec3(lattice_origin(face[axis], level, leaf_level)) + at_level;
        vec4 texel_value = textureLod(lattice, at / size, 0.0);
        values[axis] = opacity_only ? vec4(0.0, 0.0, 0.0, texel_value.r) : texel_value;
    }
    vec4 combined = combine_faces(values, direction * direction);
    if (faces == VOXGI_LOBED_FACES) {
        vec3 at = vec3(lattice_origin(VOXGI_LOBE_FACE, level, leaf_level)) + at_level;
        combined.rgb *= lobe_share(textureLod(lattice, at / size, 0.0), direction);
    }
    return falloff * combined;
}

#endif
