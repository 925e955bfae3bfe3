#version 450
// radiance_resolve_octree.comp for injection sums kept per light view in fixed point.
#extension GL_GOOGLE_include_directive : require
#define VOXGI_FIXED_POINT_SUMS
#include "radiance_resolve_octree.glsl"
