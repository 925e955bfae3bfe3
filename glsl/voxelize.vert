#version 450
#include "voxelize_common.glsl"

layout(location = 0) in vec3 in_position;
layout(location = 1) in vec3 in_normal;
layout(location = 2) in vec2 in_uv;

layout(location = 0) out vec3 v_grid_position;
layout(location = 1) out vec3 v_normal;
layout(location = 2) out vec2 v_uv;

void main() {
    v_grid_position = to_grid(in_position);
    mat3 normal_to_world = mat3(push.normal_to_world[0].xyz, push.normal_to_world[1].xyz,
                                push.normal_to_world[2].xyz);
    v_normal = normal_to_world * in_normal;
    v_uv = in_uv;
    gl_Position = vec4(0.0);
}
