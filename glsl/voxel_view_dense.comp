#version 450
// The voxel view of the dense grid (see voxel_view_body.glsl).
#extension GL_GOOGLE_include_directive : require
#include "voxel_view_body.glsl"
