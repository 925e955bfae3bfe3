#version 450
// The G-buffer fragment stage of scenes with emitters: also writes emitted radiance.
#extension GL_GOOGLE_include_directive : require
#define VOXGI_GBUFFER_EMISSION
#include "gbuffer_body.glsl"
