#version 450
// Shadow maps alone: depth, with the alpha mask (see light_view_body.glsl).
#extension GL_GOOGLE_include_directive : require
#define VOXGI_SHADOW_ONLY
#include "light_view_body.glsl"
