#version 450
// The G-buffer's vertex stage: instance transform, then the camera.
#extension GL_GOOGLE_include_directive : require
#include "constants.glsl"
#include "frame.glsl"
#include "draw.glsl"

layout(location = 0) in vec3 in_position;
layout(location = 1) in vec3 in_normal;
layout(location = 2) in vec2 in_uv;

layout(location = 0) out vec3 v_world;
layout(location = 1) out vec3 v_normal;
layout(location = 2) out vec2 v_uv;

layout(set = 0, binding = 0) uniform Frame { FrameConstants frame; };

void main() {
    vec4 world = push.model * vec4(in_position, 1.0);
    v_world = world.xyz;
    v_normal = normal_matrix() * in_normal;
    v_uv = in_uv;
    gl_Position = frame.view_proj * world;
}
