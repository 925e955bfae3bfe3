#version 450
// Direct diffuse light at every G-buffer pixel: the Lambertian radiance rho/pi * E of every
// light's shadowed irradiance (conventions in lights.glsl).
#extension GL_GOOGLE_include_directive : require
#include "constants.glsl"
#include "frame.glsl"
#include "lights.glsl"

layout(local_size_x = VOXGI_PIXEL_GROUP_EDGE, local_size_y = VOXGI_PIXEL_GROUP_EDGE) in;

layout(set = 0, binding = 0) uniform Frame { FrameConstants frame; };
layout(set = 0, binding = 1) uniform Lights { GpuLight lights[VOXGI_MAX_LIGHTS]; };
layout(set = 0, binding = 2) uniform Views { GpuLightView views[VOXGI_MAX_LIGHT_VIEWS]; };
layout(set = 0, binding = 3) uniform sampler2D depth_texture;
layout(set = 0, binding = 4) uniform sampler2D normal_texture;
layout(set = 0, binding = 5) uniform sampler2D base_texture;
layout(set = 0, binding = 6) uniform sampler2DArrayShadow shadow_maps;
layout(set = 0, binding = 7, rgba32f) uniform writeonly image2D direct_image;

#include "shadow.glsl"

const float PI = 3.14159265358979;

void main() {
    ivec2 pixel = ivec2(gl_GlobalInvocationID.xy);
    if (pixel.x >= int(frame.width) || pixel.y >= int(frame.height)) {
        return;
    }
    float depth = texelFetch(depth_texture, pixel, 0).r;
    if (!has_geometry(depth)) {
        imageStore(direct_image, pixel, vec4(0.0));
        return;
    }
    vec3 p = world_position(frame, pixel, depth);
    vec3 n = texelFetch(normal_texture, pixel, 0).xyz;
    vec3 albedo = texelFetch(base_texture, pixel, 0).rgb;
    vec3 e = vec3(0.0);
    for (uint i = 0u; i < frame.light_count; ++i) {
        vec3 to_light;
        vec3 light_e = irradiance(lights[i], p, n, to_light);
        if (any(greaterThan(light_e, vec3(0.0)))) {
            e += light_e * shadow_visibility(lights[i], p, n);
        }
    }
    imageStore(direct_image, pixel, vec4(albedo / PI * e, 1.0));
}
