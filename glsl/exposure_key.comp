#version 450
// Auto exposure, step 2: one workgroup sums the tiles' histograms (an invocation per bin) and
// exposes the mean log2 luminance of the pixels between EXPOSURE_LOW_FRACTION and
// EXPOSURE_HIGH_FRACTION of the luminance order to EXPOSURE_KEY, plus the frame's exposure
// (the compensation, a multiplier) on top. Without a pixel that sees geometry the compensation
// alone is applied, and so it is where they all see black. With adaptation, the frame moves push.adaptation of the way from the last
// reading. The CPU twin is passes::exposure::measure_exposure.
#extension GL_GOOGLE_include_directive : require
#include "constants.glsl"
#include "frame.glsl"
#include "exposure.glsl"

layout(local_size_x = VOXGI_EXPOSURE_KEY_LOCAL_SIZE) in;

layout(push_constant) uniform ExposurePush {
    float adaptation;  // the share of the step from the last reading that this frame takes
    uint has_last;     // 1: `reading` holds the exposure an earlier frame applied
} push;

layout(set = 0, binding = 0) uniform Frame { FrameConstants frame; };
layout(set = 0, binding = 1, std430) readonly buffer TileBins { uint tile_bins[]; };
layout(set = 0, binding = 2, std430) buffer Exposure { ExposureReading reading; };

shared uint bins[VOXGI_EXPOSURE_BINS];

void main() {
    uint bin = gl_LocalInvocationIndex;
    uvec2 tiles = (uvec2(frame.width, frame.height) + VOXGI_EXPOSURE_TILE_EDGE - 1u) / VOXGI_EXPOSURE_TILE_EDGE;
    uint count = 0u;
    for (uint tile = 0u; tile < tiles.x * tiles.y; ++tile) {
        count += tile_bins[tile * VOXGI_EXPOSURE_BINS + bin];
    }
    bins[bin] = count;
    barrier();
    if (bin != 0u) {
        return;
    }
    // The first bin holds black (and what rounds to it): it tells nothing of the light and is
    // not weighed.
    uint lit = 0u;
    for (uint b = 1u; b < VOXGI_EXPOSURE_BINS; ++b) {
        lit += bins[b];
    }
    float low = VOXGI_EXPOSURE_LOW_FRACTION * float(lit);
    float high = VOXGI_EXPOSURE_HIGH_FRACTION * float(lit);
    float below = 0.0;
    float weight = 0.0;
    float weighted = 0.0;
    for (uint b = 1u; b < VOXGI_EXPOSURE_BINS; ++b) {
        float above = below + float(bins[b]);
        // The part of this bin's pixels that lies in [low, high] of the order.
        float inside = max(min(above, high) - max(below, low), 0.0);
        weight += inside;
        weighted += inside * (VOXGI_EXPOSURE_LOG2_MIN + (float(b) + 0.5) * VOXGI_EXPOSURE_BIN_STOPS);
        below = above;
    }
    float mean = weight > 0.0 ? weighted / weight : log2(VOXGI_EXPOSURE_KEY);
    float ev = log2(VOXGI_EXPOSURE_KEY) - mean + log2(frame.exposure);
    if (push.has_last != 0u) {
        float last = reading.ev;
        ev = last + push.adaptation * (ev - last);
    }
    reading = ExposureReading(ev, exp2(ev), mean, bins[0] + lit);
}
