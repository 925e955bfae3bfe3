// A light's view of the scene (light_view.vert, light_view_shadow.vert): instance transform,
// then the light view's projection. The shadow-only variant passes on just the texture
// coordinates its alpha mask needs.
#extension GL_GOOGLE_include_directive : require
#include "constants.glsl"
#include "lights.glsl"
#include "draw.glsl"

layout(location = 0) in vec3 in_position;
layout(location = 1) in vec3 in_normal;
layout(location = 2) in vec2 in_uv;

#ifndef VOXGI_SHADOW_ONLY
layout(location = 0) out vec3 v_world;
layout(location = 1) out vec3 v_normal;
#endif
layout(location = 2) out vec2 v_uv;

layout(set = 0, binding = 0) uniform Views { GpuLightView views[VOXGI_MAX_LIGHT_VIEWS]; };

void main() {
    vec4 world = push.model * vec4(in_position, 1.0);
#ifndef VOXGI_SHADOW_ONLY
    v_world = world.xyz;
    v_normal = normal_matrix() * in_normal;
#endif
    v_uv = in_uv;
    gl_Position = views[push.view].view_proj * world;
}
