#version 450
// The host engine's own G-buffer fragment stage, writing what voxgi reads: the unit normal
// turned towards the camera, the linear base colour (into an sRGB target), metallic and
// roughness, and the emitted radiance times voxgi's radiance scale.

layout(push_constant) uniform Camera {
    mat4 view_proj;
    vec4 position;   // xyz: the eye; w: voxgi::gi::radiance_scale, which emission is stored with
} camera;

layout(location = 0) in vec3 v_world;
layout(location = 1) in vec3 v_normal;
layout(location = 2) in vec3 v_base;
layout(location = 3) in vec2 v_material;
layout(location = 4) in vec3 v_emission;

layout(location = 0) out vec4 out_normal;
layout(location = 1) out vec4 out_base;
layout(location = 2) out vec2 out_material;
layout(location = 3) out vec4 out_emission;

void main() {
    vec3 n = normalize(v_normal);
    if (dot(n, camera.position.xyz - v_world) < 0.0) {
        n = -n;
    }
    out_normal = vec4(n, 1.0);
    out_base = vec4(v_base, 1.0);
    out_material = v_material;
    out_emission = vec4(v_emission * camera.position.w, 1.0);
}
