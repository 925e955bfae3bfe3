#version 450
// Direct diffuse light, shadowed by the shadow maps (see direct_light_body.glsl).
#extension GL_GOOGLE_include_directive : require
#include "direct_light_body.glsl"
