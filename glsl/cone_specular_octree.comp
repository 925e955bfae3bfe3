#version 450
// Cone-traced specular light from the octree (see cone_specular_body.glsl).
#extension GL_GOOGLE_include_directive : require
#define VOXGI_STRUCTURE_OCTREE
#include "cone_specular_body.glsl"
