// What a cone or a voxel-view ray sees at p: the static structure (sample_structure, from
// cone_octree.glsl or cone_dense.glsl) and, when the scene has dynamic objects
// (traced_dynamic_faces > 0, see cone_push.glsl), their own dense lattice in `dynamic_texture`,
// composited with the static value in front: c = c_s + (1 - a_s) c_d,
// a = 1 - (1 - a_s)(1 - a_d) (premultiplied).
#ifndef VOXGI_TRACED
#define VOXGI_TRACED

#include "lattice_sample.glsl"

vec4 sample_traced(vec3 p, uint level, uint leaf_level, vec3 direction) {
    vec4 fixed_value = sample_structure(p, level, leaf_level, direction);
    if (traced_dynamic_faces == 0u) {
        return fixed_value;
    }
    // The dynamic grid covers the same volume with 2^shift times larger voxels: its own units,
    // and the same physical level, clamped to its finest.
    uint dynamic_leaf = leaf_level - push.dynamic_shift;
    vec3 at = p / float(1u << push.dynamic_shift);
    vec4 moving = sample_lattice(dynamic_texture, traced_dynamic_faces, traced_dynamic_opacity_only, at,
                                 min(level, dynamic_leaf - 1u), dynamic_leaf, direction);
    return vec4(fixed_value.rgb + (1.0 - fixed_value.a) * moving.rgb,
                1.0 - (1.0 - fixed_value.a) * (1.0 - moving.a));
}

#endif
