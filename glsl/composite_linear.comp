#version 450
// The composite's linear output alone, for auto exposure (display.comp shows it); see
// composite_body.glsl.
#extension GL_GOOGLE_include_directive : require
#define VOXGI_COMPOSITE_LINEAR_ONLY
#include "composite_body.glsl"
