#version 450
// Light-view maps for light injection: depth, normal and base colour (see light_view_body.glsl).
#extension GL_GOOGLE_include_directive : require
#include "light_view_body.glsl"
