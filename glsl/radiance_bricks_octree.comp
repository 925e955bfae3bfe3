#version 450
// The radiance brick fill into RGBA16F bricks: premultiplied radiance and opacity.
#extension GL_GOOGLE_include_directive : require
#include "radiance_bricks_octree_body.glsl"
