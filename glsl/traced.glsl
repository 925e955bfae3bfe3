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
    // The dynamic grid covers a region of the static one with 2^shift times larger voxels: p in
    // its own units, and the same physical level, clamped to its finest. A cone wider than the
    // whole region sees its root spread over a cell 2^-region_level times wider per axis, so it
    // keeps 8^region_level of it (what the region's voxels would add to a mean over that cell).
    uint dynamic_leaf = leaf_level - push.dynamic_shift - push.dynamic_levels_above;
    vec3 at = p / float(1u << push.dynamic_shift) - vec3(push.dynamic_offset.xyz);
    int region_level = int(level) - int(push.dynamic_levels_above);
    uint sampled = uint(clamp(region_level, 0, int(dynamic_leaf) - 1));
    vec4 moving = sample_lattice(dynamic_texture, traced_dynamic_faces, traced_dynamic_opacity_only, at, sampled,
                                 dynamic_leaf, direction);
    moving *= exp2(3.0 * float(min(region_level, 0)));
    return vec4(fixed_value.rgb + (1.0 - fixed_value.a) * moving.rgb,
                1.0 - (1.0 - fixed_value.a) * (1.0 - moving.a));
}

#endif
