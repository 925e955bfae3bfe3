#version 450
// Cone-traced specular light from the dense grid (see cone_specular_body.glsl).
#extension GL_GOOGLE_include_directive : require
#include "cone_specular_body.glsl"
