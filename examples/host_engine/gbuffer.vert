#version 450
// The host engine's own G-buffer vertex stage: world-space vertices, voxgi's camera matrix.

layout(push_constant) uniform Camera {
    mat4 view_proj;  // voxgi::gi::view_projection: reverse-Z, y down
    vec4 position;   // xyz: the eye; w: voxgi's radiance scale
} camera;

layout(location = 0) in vec3 in_position;
layout(location = 1) in vec3 in_normal;
layout(location = 2) in vec3 in_base;
layout(location = 3) in vec2 in_material;
layout(location = 4) in vec3 in_emission;

layout(location = 0) out vec3 v_world;
layout(location = 1) out vec3 v_normal;
layout(location = 2) out vec3 v_base;
layout(location = 3) out vec2 v_material;
layout(location = 4) out vec3 v_emission;

void main() {
    v_world = in_position;
    v_normal = in_normal;
    v_base = in_base;
    v_material = in_material;
    v_emission = in_emission;
    gl_Position = camera.view_proj * vec4(in_position, 1.0);
}
