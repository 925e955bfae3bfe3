// The dense grid's lookups for cone tracing. With `cone_faces` 0, `voxel_texture` is one
// isotropic pyramid of every level (the albedo pyramid, for AO alone). Otherwise it holds the
// leaves, and the levels above come from one pyramid per face (1: isotropic, 6: anisotropic, see
// radiance_types.glsl), mip 0 at level leaf_level - 1; an anisotropic lookup blends the three
// faces the direction travels along, weighted by the squared direction components.
#include "dense_sample.glsl"

vec4 face_sample(uint face, vec3 p, uint level, uint leaf_level) {
    uint finest = leaf_level - 1u;
    switch (min(face, cone_faces - 1u)) {
        case 0u: return sample_pyramid(face_texture_0, p, level, leaf_level, finest);
        case 1u: return sample_pyramid(face_texture_1, p, level, leaf_level, finest);
        case 2u: return sample_pyramid(face_texture_2, p, level, leaf_level, finest);
        case 3u: return sample_pyramid(face_texture_3, p, level, leaf_level, finest);
        case 4u: return sample_pyramid(face_texture_4, p, level, leaf_level, finest);
        default: return sample_pyramid(face_texture_5, p, level, leaf_level, finest);
    }
}

vec4 sample_structure(vec3 p, uint level, uint leaf_level, vec3 direction) {
    if (cone_faces == 0u || level + 1u >= leaf_level) {
        return sample_voxels(voxel_texture, p, level, leaf_level);
    }
    if (cone_faces == 1u) {
        return face_sample(0u, p, level, leaf_level);
    }
    vec3 weight = direction * direction;
    uvec3 face = uvec3(0u, 2u, 4u) + uvec3(lessThan(direction, vec3(0.0)));
    return weight.x * face_sample(face.x, p, level, leaf_level) + weight.y * face_sample(face.y, p, level, leaf_level)
         + weight.z * face_sample(face.z, p, level, leaf_level);
}
