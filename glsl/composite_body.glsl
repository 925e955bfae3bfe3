// The composite (src/passes/composite.rs): the requested output in linear values (rgb; NaN
// where no geometry) and, unless VOXGI_COMPOSITE_LINEAR_ONLY (auto exposure, whose display pass
// shows it once the exposure is measured), as an 8-bit display image. The final image is
// direct + AO * indirect + specular + emission, indirect the albedo times the diffuse cones'
// mean incoming radiance (AO darkens only the indirect, ambient term; FrameConstants::terms
// leaves terms out); see output_display.glsl for how each output is shown.
#extension GL_GOOGLE_include_directive : require
#include "constants.glsl"
#include "frame.glsl"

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
#ifndef VOXGI_COMPOSITE_LINEAR_ONLY
layout(set = 0, binding = 9, rgba8) uniform writeonly image2D display_image;
layout(set = 0, binding = 10) uniform sampler2D sky_texture;
#include "output_display.glsl"
#endif

void main() {
    ivec2 pixel = ivec2(gl_GlobalInvocationID.xy);
    if (pixel.x >= int(frame.width) || pixel.y >= int(frame.height)) {
        return;
    }
    float depth = texelFetch(depth_texture, pixel, 0).r;
    if (!has_geometry(depth)) {
        imageStore(linear_image, pixel, vec4(vec3(not_a_number()), 1.0));
#ifndef VOXGI_COMPOSITE_LINEAR_ONLY
        imageStore(display_image, pixel, vec4(shown_background(pixel, frame.exposure), 1.0));
#endif
        return;
    }
    uint kind = frame.output_kind;
    vec3 value;
    if (kind == VOXGI_FRAME_OUTPUT_AO) {
        value = vec3(imageLoad(diffuse_image, pixel).a);
    } else if (kind == VOXGI_FRAME_OUTPUT_ALBEDO) {
        value = texelFetch(base_texture, pixel, 0).rgb;
    } else if (kind == VOXGI_FRAME_OUTPUT_NORMAL) {
        value = texelFetch(normal_texture, pixel, 0).xyz;
    } else if (kind == VOXGI_FRAME_OUTPUT_DEPTH) {
        value = vec3(distance(world_position(frame, pixel, depth), ray_origin(frame, pixel)));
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
    }
    imageStore(linear_image, pixel, vec4(value, 1.0));
#ifndef VOXGI_COMPOSITE_LINEAR_ONLY
    imageStore(display_image, pixel, vec4(shown_output(kind, value, frame.exposure), 1.0));
#endif
}
