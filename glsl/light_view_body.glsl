// The light-view map's fragment stage: depth for shadows, and for light injection the normal
// facing the light and the base colour of the first surface the light meets. The shadow-only
// variant (light_view_shadow.frag) keeps just the alpha mask.
#extension GL_GOOGLE_include_directive : require
#include "constants.glsl"
#include "lights.glsl"
#include "draw.glsl"
#include "material.glsl"
#include "surface.glsl"

#ifndef VOXGI_SHADOW_ONLY
layout(location = 0) in vec3 v_world;
layout(location = 1) in vec3 v_normal;
#endif
layout(location = 2) in vec2 v_uv;

#ifndef VOXGI_SHADOW_ONLY
layout(location = 0) out vec4 out_normal;  // xyz: unit normal facing the light
layout(location = 1) out vec4 out_base;    // linear base colour (sRGB-encoded target)
#endif

layout(set = 0, binding = 0) uniform Views { GpuLightView views[VOXGI_MAX_LIGHT_VIEWS]; };
layout(set = 0, binding = 1) uniform Material { GpuMaterial material; };  // the draw's
layout(set = 0, binding = 2) uniform sampler2D base_color_texture;

void main() {
    vec4 base = material.base_color * texture(base_color_texture, v_uv);
#ifndef VOXGI_SHADOW_ONLY
    GpuLightView view = views[push.view];
    vec3 towards_light = view.perspective != 0u ? view.eye.xyz - v_world : -view.forward.xyz;
    vec3 n = facing_normal(v_normal, v_world, towards_light);
#endif
    if (masked_out(material, base.a)) {
        discard;
    }
#ifndef VOXGI_SHADOW_ONLY
    out_normal = vec4(n, 1.0);
    out_base = vec4(base.rgb, 1.0);
#endif
}
