// Auto exposure's shared pieces (see src/passes/exposure.rs): the luminance histogram's bins and
// the exposure it measures. Twin of ExposureReading in src/passes/exposure.rs, checked by
// tests/shaders.rs.
#ifndef VOXGI_EXPOSURE
#define VOXGI_EXPOSURE

struct ExposureReading {
    float ev;                   // the exposure applied, stops: the measured one + the compensation
    float multiplier;           // 2^ev
    float mean_log2_luminance;  // of the pixels weighed (EXPOSURE_LOW_FRACTION to _HIGH_FRACTION)
    uint pixels;                // pixels that saw geometry
};

// Rec. 709 luminance of linear sRGB primaries.
float luminance(vec3 rgb) {
    return dot(rgb, vec3(0.2126, 0.7152, 0.0722));
}

uint exposure_bin(float luminance) {
    float stops = log2(max(luminance, exp2(VOXGI_EXPOSURE_LOG2_MIN))) - VOXGI_EXPOSURE_LOG2_MIN;
    return uint(clamp(floor(stops / VOXGI_EXPOSURE_BIN_STOPS), 0.0, float(VOXGI_EXPOSURE_BINS - 1u)));
}

#endif
