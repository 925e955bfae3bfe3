// Punctual lights and the views they are rendered from (shadow maps and light-view maps).
// Twins of GpuLight and GpuLightView in src/gi/lighting.rs, checked by tests/shaders.rs.
//
// Conventions (KHR_lights_punctual, used numerically): a point or spot light of colour C and
// intensity I has radiant intensity C*I per steradian, so the irradiance at distance d is
// C*I*max(0, n.l)/d^2, times the extension's range window when `range` is given and its smooth
// cone falloff for spots; a directional light gives C*I*max(0, n.l).
#ifndef VOXGI_LIGHTS
#define VOXGI_LIGHTS

struct GpuLight {
    vec3 position;
    uint kind;            // VOXGI_LIGHT_*
    vec3 direction;       // the direction the light shines along
    float range;          // 0: no cutoff
    vec3 intensity;       // C * I
    uint first_view;      // its views in the light-view arrays
    float spot_scale;     // 1 / (cos(inner) - cos(outer)), for spots
    float spot_offset;    // -cos(outer) * spot_scale
    uint view_count;      // 6 for a cube of views, else 1
    float size;           // a sphere's radius (world units) or a sun's angular diameter (radians);
                          // 0: a point or parallel light
};

struct GpuLightView {
    mat4 view_proj;          // world -> clip, reverse depth
    mat4 inverse_view_proj;
    vec4 eye;                // xyz: the view's origin (perspective views)
    vec4 forward;            // xyz: the view axis
    float texel_scale;       // world size of a texel: times the view depth (perspective), or as is
    uint perspective;        // 1 for perspective views, 0 for orthographic ones
    uint light;
    uint pad0;
};

// The unshadowed irradiance at p (normal n) and the unit direction towards the light.
vec3 irradiance(GpuLight light, vec3 p, vec3 n, out vec3 to_light) {
    if (light.kind == VOXGI_LIGHT_DIRECTIONAL) {
        to_light = -light.direction;
        return light.intensity * max(dot(n, to_light), 0.0);
    }
    vec3 offset = light.position - p;
    float distance_squared = dot(offset, offset);
    to_light = distance_squared > 0.0 ? offset * inversesqrt(distance_squared) : n;
    float falloff = 1.0 / max(distance_squared, 1e-30);
    if (light.range > 0.0) {
        float ratio = distance_squared / (light.range * light.range);
        falloff *= clamp(1.0 - ratio * ratio, 0.0, 1.0);
    }
    if (light.kind == VOXGI_LIGHT_SPOT) {
        float angular = clamp(dot(light.direction, -to_light) * light.spot_scale + light.spot_offset, 0.0, 1.0);
        falloff *= angular * angular;
    }
    return light.intensity * max(dot(n, to_light), 0.0) * falloff;
}

// Which of a light's views sees p: the cube face of the major axis of p - position for six
// views (faces in the order +x, -x, +y, -y, +z, -z), else its only view.
uint light_view_of(GpuLight light, vec3 p) {
    if (light.view_count < 6u) {
        return light.first_view;
    }
    vec3 d = p - light.position;
    vec3 a = abs(d);
    uint face = (a.x >= a.y && a.x >= a.z) ? (d.x >= 0.0 ? 0u : 1u)
              : (a.y >= a.z ? (d.y >= 0.0 ? 2u : 3u) : (d.z >= 0.0 ? 4u : 5u));
    return light.first_view + face;
}

#endif
