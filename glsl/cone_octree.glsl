// The octree's lookups for cone tracing: bricks whose `cone_faces` faces (1: isotropic, 6:
// anisotropic, see opacity.glsl; 7: with the lit-side lobe, whose share toward the cone's
// origin scales the colour, lobe_share) lie side by side along x in `voxel_texture`, holding radiance
// and opacity, or with `cone_opacity_only` the directional opacity alone, one texel holding it
// along x, y and z (axis_opacity in opacity.glsl). An anisotropic lookup combines the three
// faces the direction travels along (combine_faces); the node is found once for all three.
// Packed radiance bricks (`cone_packed_radiance`, anisotropic only) hold the colour alone: a
// face's opacity is the same along +a and -a (opacity.glsl), so it is read from the opacity
// bricks, laid out like one face of the radiance bricks, in one more fetch for all three faces.
#include "octree_nodes.glsl"
#include "octree_sample.glsl"
#include "opacity.glsl"
#include "lattice_fringe.glsl"

vec4 sample_structure(vec3 p, uint level, uint leaf_level, vec3 direction) {
    float resolution = float(1u << leaf_level);
    float falloff = outside_falloff(p, float(1u << (leaf_level - level - 1u)), resolution);
    vec3 texel;
    if (falloff <= 0.0 || !brick_texel(clamp(p, vec3(0.0), vec3(resolution)), level, leaf_level, texel)) {
        return vec4(0.0);
    }
    vec3 size = vec3(textureSize(voxel_texture, 0));
    if (cone_opacity_only) {
        vec3 opacity = textureLod(voxel_texture, texel / size, 0.0).xyz;
        vec4 faces[3] = vec4[3](vec4(vec3(0.0), opacity.x), vec4(vec3(0.0), opacity.y), vec4(vec3(0.0), opacity.z));
        return falloff * combine_faces(faces, direction * direction);
    }
    if (cone_faces <= 1u) {
        return falloff * textureLod(voxel_texture, texel / size, 0.0);
    }
    float face_width = float(VOXGI_BRICK_POOL_WIDTH * VOXGI_BRICK_SIZE);
    uvec3 face = uvec3(0u, 2u, 4u) + uvec3(lessThan(direction, vec3(0.0)));
    vec4 faces[3];
    for (int axis = 0; axis < 3; ++axis) {
        vec3 at = texel + vec3(float(face[axis]) * face_width, 0.0, 0.0);
        faces[axis] = textureLod(voxel_texture, at / size, 0.0);
    }
    if (cone_packed_radiance) {
        vec3 opacity = textureLod(packed_opacity_texture, texel / vec3(textureSize(packed_opacity_texture, 0)), 0.0).xyz;
        for (int axis = 0; axis < 3; ++axis) {
            // Filtered from 8-bit texels, a small opacity can come out 0 where the colour's
            // filter (in float) does not: such a face must add no colour, or combine_faces
            // would divide it by the other faces' opacity.
            faces[axis] = opacity[axis] > 0.0 ? vec4(faces[axis].rgb, opacity[axis]) : vec4(0.0);
        }
    }
    vec4 combined = combine_faces(faces, direction * direction);
    if (cone_faces == VOXGI_LOBED_FACES) {
        vec4 lobe = textureLod(voxel_texture, (texel + vec3(float(VOXGI_LOBE_FACE) * face_width, 0.0, 0.0)) / size, 0.0);
        combined.rgb *= lobe_share(lobe, direction);
    }
    return falloff * combined;
}

// Whether the leaf voxel holding grid position p (inside the grid) is occupied (walked from the
// root).
bool leaf_occupied(vec3 p, uint leaf_level) {
    uint node = find_cell(uvec3(p), leaf_level);
    return node != INVALID_NODE && node_occupied(node);
}
