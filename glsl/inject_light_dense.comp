#version 450
// Light injection into the dense grid's voxels (see inject_light_body.glsl).
#extension GL_GOOGLE_include_directive : require
#include "inject_light_body.glsl"
