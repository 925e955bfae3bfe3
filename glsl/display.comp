#version 450
// Auto exposure, step 3: the display image of the composite's linear output, shown as the
// composite shows it (output_display.glsl) at the exposure the key pass measured.
#extension GL_GOOGLE_include_directive : require
#include "constants.glsl"
#include "frame.glsl"
#include "exposure.glsl"

layout(local_size_x = VOXGI_PIXEL_GROUP_EDGE, local_size_y = VOXGI_PIXEL_GROUP_EDGE) in;

layout(set = 0, binding = 0) uniform Frame { FrameConstants frame; };
layout(set = 0, binding = 1, rgba32f) uniform readonly image2D linear_image;
layout(set = 0, binding = 2, std430) readonly buffer Exposure { ExposureReading reading; };
layout(set = 0, binding = 3, rgba8) uniform writeonly image2D display_image;
layout(set = 0, binding = 4) uniform sampler2D sky_texture;
#include "output_display.glsl"

void main() {
    ivec2 pixel = ivec2(gl_GlobalInvocationID.xy);
    if (pixel.x >= int(frame.width) || pixel.y >= int(frame.height)) {
        return;
    }
    vec3 value = imageLoad(linear_image, pixel).rgb;
    bool seen = !any(isnan(value));
    vec3 shown = seen ? shown_output(frame.output_kind, value, reading.multiplier)
                      : shown_background(pixel, reading.multiplier);
    imageStore(display_image, pixel, vec4(shown, 1.0));
}
