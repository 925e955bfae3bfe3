#version 450
// The radiance brick fill into packed bricks (R11G11B10F): premultiplied radiance alone; the
// cones read the opacity from the octree's opacity bricks instead (cone_octree.glsl).
#extension GL_GOOGLE_include_directive : require
#define VOXGI_PACKED_RADIANCE_BRICKS
#include "radiance_bricks_octree_body.glsl"
