// The share of a cone's solid angle above a surface, for passes whose cones may dip below it.
#ifndef VOXGI_CONE_ABOVE
#define VOXGI_CONE_ABOVE

// The fraction of the solid angle of a cone of half-angle `half_angle` about the unit `axis` that
// lies above the plane of the unit normal `n`: the overlap of two spherical caps (Tovchigrechko
// and Vakser 2001), the plane's side a cap of half-angle pi/2.
float above_fraction(vec3 axis, vec3 n, float half_angle) {
    const float HALF_PI = 1.57079632679490;
    const float PI = 3.14159265358979;
    float cos_gamma = clamp(dot(axis, n), -1.0, 1.0);
    float gamma = acos(cos_gamma);
    if (gamma + half_angle <= HALF_PI) {
        return 1.0;
    }
    if (gamma - half_angle >= HALF_PI) {
        return 0.0;
    }
    float s = sin(half_angle);
    float c = cos(half_angle);
    float sin_gamma = sqrt(max(1.0 - cos_gamma * cos_gamma, 1e-12));
    float overlap = 2.0 * (PI - acos(clamp(cos_gamma / s, -1.0, 1.0)) -
                           c * acos(clamp(-cos_gamma * c / (sin_gamma * s), -1.0, 1.0)));
    return clamp(overlap / (2.0 * PI * (1.0 - c)), 0.0, 1.0);
}

#endif
