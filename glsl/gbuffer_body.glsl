// The G-buffer's fragment stage (gbuffer.frag, and gbuffer_emissive.frag with an emission
// target): the shading normal facing the camera, base colour, metallic-roughness.
#extension GL_GOOGLE_include_directive : require
#include "constants.glsl"
#include "frame.glsl"
#include "draw.glsl"
#include "material.glsl"
#include "surface.glsl"

layout(location = 0) in vec3 v_world;
layout(location = 1) in vec3 v_normal;
layout(location = 2) in vec2 v_uv;

layout(location = 0) out vec4 out_normal;    // xyz: unit normal facing the camera
layout(location = 1) out vec4 out_base;      // linear base colour (sRGB-encoded target)
layout(location = 2) out vec2 out_material;  // metallic, roughness
#ifdef VOXGI_GBUFFER_EMISSION
layout(location = 3) out vec4 out_emission;  // emitted radiance x FrameConstants::radiance_scale
#endif

layout(set = 0, binding = 0) uniform Frame { FrameConstants frame; };
layout(set = 0, binding = 1) uniform Material { GpuMaterial material; };  // the draw's
layout(set = 0, binding = 2) uniform sampler2D base_color_texture;
layout(set = 0, binding = 3) uniform sampler2D metallic_roughness_texture;
layout(set = 0, binding = 4) uniform sampler2D emissive_texture;

void main() {
    // Every implicit-derivative lookup before the discard, in uniform control flow.
    vec4 base = material.base_color * texture(base_color_texture, v_uv);
    vec4 metallic_roughness = texture(metallic_roughness_texture, v_uv);
    vec3 emissive = material.emissive.rgb * texture(emissive_texture, v_uv).rgb;
    vec3 n = facing_normal(v_normal, v_world, ray_origin(frame, ivec2(gl_FragCoord.xy)) - v_world);
    if (masked_out(material, base.a)) {
        discard;
    }
    out_normal = vec4(n, 1.0);
    out_base = vec4(base.rgb, 1.0);
    out_material = vec2(material.metallic * metallic_roughness.b, material.roughness * metallic_roughness.g);
#ifdef VOXGI_GBUFFER_EMISSION
    out_emission = vec4(emissive * frame.radiance_scale, 1.0);
#endif
}
