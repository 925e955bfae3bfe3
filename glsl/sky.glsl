// The sky map (src/scene/sky.rs, uploaded by src/passes/sky.rs) as the cone passes see it, for
// shaders that declare `sky_texture` (an equirectangular RGBA16F mip chain, trilinear, u
// wrapping) and the frame constants `frame`. Direction d lies at u = 1/2 + atan2(d.x, -d.z) / 2pi,
// v = acos(d.y) / pi, twin of `sky_uv` in src/scene/sky.rs.
#ifndef VOXGI_SKY
#define VOXGI_SKY

const float SKY_PI = 3.14159265358979;

vec2 sky_uv(vec3 d) {
    vec2 across = vec2(d.x, -d.z);
    // At the poles every azimuth is the same point; GLSL leaves atan(0, 0) undefined.
    float azimuth = dot(across, across) > 0.0 ? atan(across.x, across.y) : 0.0;
    return vec2(0.5 + azimuth / (2.0 * SKY_PI), acos(clamp(d.y, -1.0, 1.0)) / SKY_PI);
}

// The sky's mean radiance (physical units) over a cone about the unit direction d of tangent
// of half-angle `tan_half_angle`: the level whose horizon texels span the cone's solid angle,
// 1/2 log2(solid angle / texel solid angle), blended with the next.
vec3 sky_radiance(vec3 d, float tan_half_angle) {
    float cos_half = inversesqrt(1.0 + tan_half_angle * tan_half_angle);
    float solid_angle = 2.0 * SKY_PI * (1.0 - cos_half);
    ivec2 size = textureSize(sky_texture, 0);
    float texel = 2.0 * SKY_PI * SKY_PI / float(size.x * size.y);
    float lod = 0.5 * log2(max(solid_angle / texel, 1e-30));
    return textureLod(sky_texture, sky_uv(d), lod).rgb * frame.sky_scale;
}

#endif
