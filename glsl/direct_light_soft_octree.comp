#version 450
// Direct diffuse light, lights with a size shadowed by cones through the octree (see
// direct_light_body.glsl).
#extension GL_GOOGLE_include_directive : require
#define VOXGI_SOFT_SHADOWS
#define VOXGI_STRUCTURE_OCTREE
#include "direct_light_body.glsl"
