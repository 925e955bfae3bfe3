#version 450
// The G-buffer fragment stage of scenes without emitters (see gbuffer_body.glsl).
#extension GL_GOOGLE_include_directive : require
#include "gbuffer_body.glsl"
