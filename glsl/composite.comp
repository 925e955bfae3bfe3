#version 450
// The frame's last pass: the requested output in linear values (rgb; NaN where no geometry) and
// as an 8-bit display image. The final image is direct + AO * indirect + specular + emission,
// indirect the albedo times the diffuse cones' mean incoming radiance
// (AO darkens only the indirect, ambient term; FrameConstants::terms leaves terms out), exposed, tone-mapped with the ACES fit of
// Narkowicz (2015) and sRGB-encoded; AO and normals are shown as their values (normals as
// n * 0.5 + 0.5), albedo sRGB-encoded, depth as 1 - distance / scene depth. Where no geometry is
// seen the final image shows the sky (its finest level), if the frame gathers one.
#extension GL_GOOGLE_include_directive : require
#include "constants.glsl"
#include "frame.glsl"
#include "display.glsl"

layout(local_size_x = VOXGI_PIXEL_GROUP_EDGE, local_size_y = VOXGI_PIXEL_GROUP_EDGE) in;

layout(set = 0, binding = 0) uniform Frame { FrameConstants frame; };
layout(set = 0, binding = 1) uniform sampler2D depth_texture;
layout(set = 0, binding = 2) uniform sampler2D normal_texture;
layout(set = 0, binding = 3) uniform sampler2D base_texture;
layout(set = 0, binding = 4) uniform sampler2D emission_texture;
layout(set = 0, binding = 5, rgba32f) uniform readonly image2D direct_image;
// rgb: the mean incoming radiance the diffuse cones gathered; a: AO.
layout(set = 0, binding = 6, rgba32f) uniform readonly image2D diffuse_image;
layout(set = 0, binding = 7, rgba32f) uniform readonly image2D specular_image;
layout(set = 0, binding = 8, rgba32f) uniform writeonly image2D linear_image;
layout(set = 0, binding = 9, rgba8) uniform writeonly image2D display_image;
layout(set = 0, binding = 10) uniform sampler2D sky_texture;
#include "sky.glsl"

void main() {
    ivec2 pixel = ivec2(gl_GlobalInvocationID.xy);
    if (pixel.x >= int(frame.width) || pixel.y >= int(frame.height)) {
        return;
    }
    float depth = texelFetch(depth_texture, pixel, 0).r;
    if (!has_geometry(depth)) {
        // The final image shows the sky where a frame gathers one; the linear output keeps NaN.
        vec3 background = vec3(0.0);
        if (frame.output_kind == VOXGI_FRAME_OUTPUT_FINAL && frame.sky_scale > 0.0) {
            background = srgb_encode(aces(sky_radiance(view_direction(frame, pixel), 0.0) * frame.exposure));
        }
        imageStore(linear_image, pixel, vec4(vec3(not_a_number()), 1.0));
        imageStore(display_image, pixel, vec4(background, 1.0));
        return;
    }
    uint kind = frame.output_kind;
    vec3 value;
    vec3 shown;
    if (kind == VOXGI_FRAME_OUTPUT_AO) {
        value = vec3(imageLoad(diffuse_image, pixel).a);
        shown = value;
    } else if (kind == VOXGI_FRAME_OUTPUT_ALBEDO) {
        value = texelFetch(base_texture, pixel, 0).rgb;
        shown = srgb_encode(value);
    } else if (kind == VOXGI_FRAME_OUTPUT_NORMAL) {
        value = texelFetch(normal_texture, pixel, 0).xyz;
        shown = value * 0.5 + 0.5;
    } else if (kind == VOXGI_FRAME_OUTPUT_DEPTH) {
        value = vec3(distance(world_position(frame, pixel, depth), frame.camera_position.xyz));
        shown = vec3(1.0 - value.x / max(frame.camera_position.w, 1e-30));
    } else {
        vec4 diffuse = imageLoad(diffuse_image, pixel);
        // Lambertian: the outgoing indirect radiance is rho times the mean incoming radiance.
        diffuse.rgb *= texelFetch(base_texture, pixel, 0).rgb;
        if (kind == VOXGI_FRAME_OUTPUT_DIRECT) {
            value = imageLoad(direct_image, pixel).rgb;
        } else if (kind == VOXGI_FRAME_OUTPUT_INDIRECT) {
            value = diffuse.rgb;
        } else if (kind == VOXGI_FRAME_OUTPUT_SPECULAR) {
            value = imageLoad(specular_image, pixel).rgb;
        } else {
            // A term that is off was not computed: its image is a zero stand-in or stale.
            uint terms = frame.terms;
            float ao = (terms & VOXGI_FRAME_TERM_AO) != 0u ? diffuse.a : 1.0;
            vec3 indirect = (terms & VOXGI_FRAME_TERM_INDIRECT) != 0u ? ao * diffuse.rgb : vec3(0.0);
            vec3 specular = (terms & VOXGI_FRAME_TERM_SPECULAR) != 0u ? imageLoad(specular_image, pixel).rgb : vec3(0.0);
            value = imageLoad(direct_image, pixel).rgb + indirect + specular + texelFetch(emission_texture, pixel, 0).rgb / frame.radiance_scale;
        }
        shown = srgb_encode(aces(value * frame.exposure));
    }
    imageStore(linear_image, pixel, vec4(value, 1.0));
    imageStore(display_image, pixel, vec4(clamp(shown, 0.0, 1.0), 1.0));
}
