#version 450
// Cone-traced diffuse light from the dense grid (see cone_diffuse_body.glsl).
#extension GL_GOOGLE_include_directive : require
#include "cone_diffuse_body.glsl"
