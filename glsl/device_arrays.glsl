// Arrays that shaders reach through buffer device addresses (GL_EXT_buffer_reference) instead of
// descriptors. A descriptor addresses at most maxStorageBufferRange (128 MiB on lavapipe, the
// minimum Vulkan allows); an address reaches the whole buffer, so the arrays that grow with a
// scene's triangles and nodes (the fragment list, the hybrid voxelizer's triangle lists, the
// octree's child words, values, cells and opacity, its leaf accumulators and occupancy bitmaps,
// and the octree's radiance) are passed as addresses and are bounded only by the buffer size.
// Passes that only read such an array fetch it through a texel buffer view where they can
// (maxTexelBufferElements counts elements, not bytes: see VOXGI_OCTREE_TEXEL_SET in
// octree_common.glsl), which llvmpipe loads without a loop over the lanes.
#ifndef VOXGI_DEVICE_ARRAYS
#define VOXGI_DEVICE_ARRAYS
#extension GL_EXT_buffer_reference : require
#include "voxel_types.glsl"

layout(buffer_reference, std430, buffer_reference_align = 16) buffer FragmentArray { VoxelFragment at[]; };
layout(buffer_reference, std430, buffer_reference_align = 16) buffer Vec4Array { vec4 at[]; };
// Written once by one pass and read by later ones (the hybrid voxelizer's triangle lists).
layout(buffer_reference, std430, buffer_reference_align = 4) buffer WritableIndexArray { uint at[]; };
// Coherent: the build flags child words and counts with atomics.
layout(buffer_reference, std430, buffer_reference_align = 4) coherent buffer UintArray { uint at[]; };
#ifdef VOXGI_INT64
// For shaders that enable the 64-bit integer types and define VOXGI_INT64 before including this.
// Two 32-bit fields a word, added with one 64-bit atomic (the octree's leaf accumulators; coherent
// for their compare-and-swap loop).
layout(buffer_reference, std430, buffer_reference_align = 8) coherent buffer Uint64Array { uint64_t at[]; };
// A uvec4 per element moved as two 64-bit components (see node_values in octree_common.glsl).
layout(buffer_reference, std430, buffer_reference_align = 16) buffer U64vec2Array { u64vec2 at[]; };
#endif

#endif
