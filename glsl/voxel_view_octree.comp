#version 450
// The voxel view of the octree (see voxel_view_body.glsl).
#extension GL_GOOGLE_include_directive : require
#define VOXGI_STRUCTURE_OCTREE
#include "voxel_view_body.glsl"
