#version 450
// Light injection into the octree's leaves, with fixed-point sums (see inject_light_body.glsl).
#extension GL_GOOGLE_include_directive : require
#define VOXGI_STRUCTURE_OCTREE
#define VOXGI_FIXED_POINT_SUMS
#include "inject_light_body.glsl"
