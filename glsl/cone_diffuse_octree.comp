#version 450
// Cone-traced diffuse light from the octree (see cone_diffuse_body.glsl).
#extension GL_GOOGLE_include_directive : require
#define VOXGI_STRUCTURE_OCTREE
#include "cone_diffuse_body.glsl"
