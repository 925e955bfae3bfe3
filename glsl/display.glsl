// Display encoding shared by the composite and the voxel view: the ACES filmic fit of
// Narkowicz (2015) and the sRGB transfer function (storage images cannot be sRGB formats).
#ifndef VOXGI_DISPLAY
#define VOXGI_DISPLAY

vec3 aces(vec3 x) {
    return clamp(x * (2.51 * x + 0.03) / (x * (2.43 * x + 0.59) + 0.14), 0.0, 1.0);
}

vec3 srgb_encode(vec3 linear) {
    vec3 c = clamp(linear, 0.0, 1.0);
    return mix(c * 12.92, 1.055 * pow(c, vec3(1.0 / 2.4)) - 0.055, greaterThan(c, vec3(0.0031308)));
}

#endif
