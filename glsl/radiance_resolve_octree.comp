#version 450
// Adds one light's injected radiance to each leaf (see radiance_resolve_octree.glsl).
#extension GL_GOOGLE_include_directive : require
#include "radiance_resolve_octree.glsl"
