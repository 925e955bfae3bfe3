// Directional opacity: what a ray travelling along each of the six faces (+x, -x, +y, -y, +z,
// -z) sees of a cell. A leaf is opaque or empty from every side; a parent composites its two
// children along the face's axis front to back (a = a_front + (1 - a_front) a_back) and
// averages the four pairs, so a thin wall stays opaque along its normal at every level where an
// average over the 8 children would fade it to 1/2, 1/4, ... The radiance filter
// (radiance_types.glsl) does the same to premultiplied colour.
//
// For opacity alone the order does not matter: a_front + (1 - a_front) a_back =
// 1 - (1 - a_front)(1 - a_back), so +a and -a see the same. The octree therefore keeps one
// opacity per axis (RGB8 in its nodes and bricks; axis_opacity below); colour depends on the
// order, so radiance keeps six faces.
#ifndef VOXGI_OPACITY
#define VOXGI_OPACITY
#extension GL_GOOGLE_include_directive : require
#include "constants.glsl"

// A parent's opacity along face `face` from its 8 children's (octant order x | y << 1 | z << 2).
float filter_opacity(float children[8], uint face) {
    uint bit = 1u << (face / 2u);
    bool positive = (face & 1u) == 0u;
    float sum = 0.0;
    for (uint c = 0u; c < 8u; ++c) {
        if ((c & bit) != 0u) {
            continue;  // each pair once, from its lower child
        }
        float front = positive ? children[c] : children[c | bit];
        float back = positive ? children[c | bit] : children[c];
        sum += front + (1.0 - front) * back;
    }
    return sum / 4.0;
}

// A parent's opacity along axis `axis` from its 8 children's.
float filter_axis_opacity(float children[8], uint axis) {
    return filter_opacity(children, 2u * axis);
}

// An octree node's opacity along each axis: x, y, z in red, green, blue of one RGBA8 word.
vec3 axis_opacity(uint packed) {
    return unpackUnorm4x8(packed).xyz;
}

uint pack_axis_opacity(vec3 opacity) {
    return packUnorm4x8(vec4(opacity, 0.0));
}

// A leaf's: opaque along every axis.
const uint OPAQUE_AXIS_OPACITY = 0x00ffffffu;

// A lookup seen along a direction from the three faces it travels along, weighted by the
// squared direction components w (which sum to 1). Transmittances combine geometrically,
// T = T_x^w_x T_y^w_y T_z^w_z, so a wall crossed at any angle but edge-on stays opaque (a plain
// weighted mean of opacities would let an oblique ray see through a wall); the colour is the
// faces' weighted mean colour at that opacity. Values are premultiplied by opacity.
// The price: T is 0 wherever a face is wholly opaque and has any weight, so a wide sample that
// touches a floor blocks a cone running nearly along it as fully as one aimed into it, which
// darkens AO beside floors and walls (flooring T_f at the bricks' 8-bit step, or a weighted
// mean, brightens AO towards the reference but darkens the indirect light gathered through the
// same samples).
vec4 combine_faces(vec4 faces[3], vec3 weight) {
    float transmittance = 1.0;
    float weighted_opacity = 0.0;
    vec3 weighted_colour = vec3(0.0);
    for (int axis = 0; axis < 3; ++axis) {
        float opacity = clamp(faces[axis].a, 0.0, 1.0);
        transmittance *= opacity >= 1.0 ? (weight[axis] > 0.0 ? 0.0 : 1.0) : pow(1.0 - opacity, weight[axis]);
        weighted_opacity += weight[axis] * opacity;
        weighted_colour += weight[axis] * faces[axis].rgb;
    }
    float opacity = 1.0 - transmittance;
    return weighted_opacity > 0.0 ? vec4(weighted_colour * (opacity / weighted_opacity), opacity) : vec4(0.0);
}

// The share of a lookup's radiance that travels back toward the cone's origin, from its lobe
// (the lobe face of lobed radiance, VOXGI_LOBED_FACES): xyz over w is the mean normal m of the
// lit surface there, whose length r says how much its normals agree. Lit on one side (r = 1),
// the surface sends its radiance to the viewers above its plane (the share rising over
// VOXGI_LOBE_RAMP_COSINE of the cosine toward the viewer) and none to those in or behind it;
// normals that disagree (a corner, a two-sided lit surface, a coarse cell) and radiance
// without a lobe (emission, which adds to w alone) blend toward the isotropic share 1.
float lobe_share(vec4 lobe, vec3 direction) {
    if (lobe.w <= 0.0) {
        return 1.0;
    }
    vec3 m = lobe.xyz / lobe.w;
    float r = length(m);
    if (r <= 0.0) {
        return 1.0;
    }
    float toward = dot(m / r, -direction);
    return 1.0 - min(r, 1.0) * (1.0 - clamp(toward / VOXGI_LOBE_RAMP_COSINE, 0.0, 1.0));
}

#endif
