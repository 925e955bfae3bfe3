#version 450
// Light-view maps for injection (see light_view_vertex.glsl).
#extension GL_GOOGLE_include_directive : require
#include "light_view_vertex.glsl"
