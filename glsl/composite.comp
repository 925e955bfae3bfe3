#version 450
// The composite with its display image (a fixed exposure); see composite_body.glsl.
#extension GL_GOOGLE_include_directive : require
#include "composite_body.glsl"
