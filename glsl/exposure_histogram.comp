#version 450
// Auto exposure, step 1: the log2-luminance histogram of one EXPOSURE_TILE_EDGE-pixel tile of
// the linear output, pixels that see geometry only. Each workgroup writes its tile's row whole:
// no atomics between workgroups, nothing to clear, the same counts in any order.
#extension GL_GOOGLE_include_directive : require
#include "constants.glsl"
#include "frame.glsl"
#include "exposure.glsl"

layout(local_size_x = VOXGI_EXPOSURE_GROUP_LOCAL_SIZE, local_size_y = VOXGI_EXPOSURE_GROUP_LOCAL_SIZE) in;

layout(set = 0, binding = 0) uniform Frame { FrameConstants frame; };
layout(set = 0, binding = 1, rgba32f) uniform readonly image2D linear_image;
layout(set = 0, binding = 2, std430) writeonly buffer TileBins { uint tile_bins[]; };

const uint GROUP_SIZE = VOXGI_EXPOSURE_GROUP_EDGE * VOXGI_EXPOSURE_GROUP_EDGE;
const uint PIXELS_PER_SIDE = VOXGI_EXPOSURE_TILE_EDGE / VOXGI_EXPOSURE_GROUP_EDGE;

shared uint bins[VOXGI_EXPOSURE_BINS];

void main() {
    uint lane = gl_LocalInvocationIndex;
    for (uint bin = lane; bin < VOXGI_EXPOSURE_BINS; bin += GROUP_SIZE) {
        bins[bin] = 0u;
    }
    barrier();
    ivec2 tile_origin = ivec2(gl_WorkGroupID.xy) * int(VOXGI_EXPOSURE_TILE_EDGE);
    for (uint i = 0u; i < PIXELS_PER_SIDE * PIXELS_PER_SIDE; ++i) {
        ivec2 step = ivec2(i % PIXELS_PER_SIDE, i / PIXELS_PER_SIDE) * int(VOXGI_EXPOSURE_GROUP_EDGE);
        ivec2 pixel = tile_origin + ivec2(gl_LocalInvocationID.xy) + step;
        if (pixel.x < int(frame.width) && pixel.y < int(frame.height)) {
            vec3 value = imageLoad(linear_image, pixel).rgb;
            // NaN: the pixel sees no geometry.
            if (!any(isnan(value))) {
                atomicAdd(bins[exposure_bin(luminance(value))], 1u);
            }
        }
    }
    barrier();
    uint tile = gl_WorkGroupID.y * gl_NumWorkGroups.x + gl_WorkGroupID.x;
    for (uint bin = lane; bin < VOXGI_EXPOSURE_BINS; bin += GROUP_SIZE) {
        tile_bins[tile * VOXGI_EXPOSURE_BINS + bin] = bins[bin];
    }
}
