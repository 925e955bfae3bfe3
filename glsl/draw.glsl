// Per-draw push constants of the passes that rasterise the scene (G-buffer, light views). Twin
// of DrawPush in src/passes/gbuffer.rs, checked by tests/shaders.rs.
#ifndef VOXGI_DRAW
#define VOXGI_DRAW

layout(push_constant) uniform DrawPush {
    mat4 model;               // the instance's transform
    vec4 normal_to_world[3];  // columns of its inverse-transpose
    uint view;                // the light view rendered (light-view pass)
} push;

mat3 normal_matrix() {
    return mat3(push.normal_to_world[0].xyz, push.normal_to_world[1].xyz, push.normal_to_world[2].xyz);
}

#endif
