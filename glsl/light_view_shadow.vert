#version 450
// Shadow maps alone (see light_view_vertex.glsl).
#extension GL_GOOGLE_include_directive : require
#define VOXGI_SHADOW_ONLY
#include "light_view_vertex.glsl"
