// How the composite and the display pass show each output, for shaders that declare
// `sky_texture` and the frame constants `frame`: lit outputs (final, direct, indirect,
// specular) x exposure, tone-mapped with the ACES fit and sRGB-encoded; AO as its value, albedo
// sRGB-encoded, normals as n * 0.5 + 0.5, depth as 1 - distance / scene depth. Where no
// geometry is seen the final image shows the sky (its finest level), if the frame gathers one.
#ifndef VOXGI_OUTPUT_DISPLAY
#define VOXGI_OUTPUT_DISPLAY

#include "display.glsl"
#include "sky.glsl"

vec3 shown_output(uint kind, vec3 value, float exposure) {
    vec3 shown;
    if (kind == VOXGI_FRAME_OUTPUT_AO) {
        shown = value;
    } else if (kind == VOXGI_FRAME_OUTPUT_ALBEDO) {
        shown = srgb_encode(value);
    } else if (kind == VOXGI_FRAME_OUTPUT_NORMAL) {
        shown = value * 0.5 + 0.5;
    } else if (kind == VOXGI_FRAME_OUTPUT_DEPTH) {
        shown = vec3(1.0 - value.x / max(frame.camera_position.w, 1e-30));
    } else {
        shown = srgb_encode(aces(value * exposure));
    }
    return clamp(shown, 0.0, 1.0);
}

vec3 shown_background(ivec2 pixel, float exposure) {
    if (frame.output_kind == VOXGI_FRAME_OUTPUT_FINAL && frame.sky_scale > 0.0) {
        return srgb_encode(aces(sky_radiance(view_direction(frame, pixel), 0.0) * exposure));
    }
    return vec3(0.0);
}

#endif
