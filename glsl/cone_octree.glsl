// The octree's lookups for cone tracing: bricks whose `cone_faces` faces (1: isotropic, 6:
// anisotropic, see radiance_types.glsl) lie side by side along x in `voxel_texture`. An
// anisotropic lookup blends the three faces the direction travels along, weighted by the
// squared direction components (which sum to 1); the node is found once for all three.
#include "octree_nodes.glsl"
#include "octree_sample.glsl"

vec4 sample_structure(vec3 p, uint level, uint leaf_level, vec3 direction) {
    vec3 texel;
    if (!brick_texel(p, level, leaf_level, texel)) {
        return vec4(0.0);
    }
    vec3 size = vec3(textureSize(voxel_texture, 0));
    if (cone_faces <= 1u) {
        return textureLod(voxel_texture, texel / size, 0.0);
    }
    float face_width = float(VOXGI_BRICK_POOL_WIDTH * VOXGI_BRICK_SIZE);
    vec3 weight = direction * direction;
    uvec3 face = uvec3(0u, 2u, 4u) + uvec3(lessThan(direction, vec3(0.0)));
    vec4 value = vec4(0.0);
    for (int axis = 0; axis < 3; ++axis) {
        vec3 at = texel + vec3(float(face[axis]) * face_width, 0.0, 0.0);
        value += weight[axis] * textureLod(voxel_texture, at / size, 0.0);
    }
    return value;
}
