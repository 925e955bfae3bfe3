#version 450
// Light injection into the octree's leaves (see inject_light_body.glsl).
#extension GL_GOOGLE_include_directive : require
#define VOXGI_STRUCTURE_OCTREE
#include "inject_light_body.glsl"
