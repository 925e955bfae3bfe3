// Push constants of the cone passes (cone_diffuse_body.glsl, cone_specular_body.glsl); twin of
// `ConePush` in src/passes/cone_trace.rs.
#ifndef VOXGI_CONE_PUSH
#define VOXGI_CONE_PUSH
#include "device_arrays.glsl"

// The bounce pass's block (VOXGI_BOUNCE_PUSH) is the cone passes' with the leaves' arrays after.
#ifdef VOXGI_BOUNCE_PUSH
#define VOXGI_CONE_PUSH_BLOCK BouncePush
#else
#define VOXGI_CONE_PUSH_BLOCK ConePush
#endif
layout(push_constant) uniform VOXGI_CONE_PUSH_BLOCK {
    uint gather_radiance;  // diffuse: 0 AO only (voxel_texture holds opacity), 1 AO and indirect
                           // light; the specular cone always gathers radiance
    uint faces;            // directions of the traced structure (see cone_octree / cone_dense)
    uint opacity_only;     // 1: the traced image holds directional opacity alone (dense: six
                           // faces, in red; octree: x, y, z in red, green, blue)
    uint dynamic_faces;    // directions of the dynamic objects' lattice; 0: the scene has none
    uint dynamic_opacity_only;  // 1: that lattice holds opacity alone, in red
    uint dynamic_shift;    // the dynamic grid's voxels are 2^this times the static grid's
    uint packed_radiance;  // 1: the traced radiance bricks hold colour alone (R11G11B10F), the
                           // opacity is read from the octree's opacity bricks
    uint dynamic_levels_above;  // the static grid's root is this many levels above the dynamic
                                // grid's, which covers a region of it
    UintArray nodes;       // the octree's child words (octree variants only; see octree_nodes.glsl)
    uint sky;              // 1: cones that leave the volume gather the sky (sky.glsl)
    uint pad3;
    uvec4 dynamic_offset;  // xyz: the dynamic grid's minimum corner, in its voxels from the static
                           // grid's origin
#ifdef VOXGI_BOUNCE_PUSH
    // The bounce pass's arrays (bounce_octree.comp; `BouncePush` in src/passes/bounce.rs), per
    // leaf from the leaf level's first node: the tiles' cells (node_cell in octree_nodes.glsl),
    // the leaves' surfaces (two words each: albedo and normal * 0.5 + 0.5, RGBA8), their
    // direct radiance and lobes (the injection's and the emission's, kept), and the radiance and
    // lobes the pass writes.
    UintArray node_cells;
    UintArray leaf_surfaces;
    Vec4Array leaf_direct;
    Vec4Array lobe_direct;
    Vec4Array leaf_radiance;
    Vec4Array leaf_lobes;
#endif
} push;

#ifdef VOXGI_CONE_SPECIALIZED
// The cone passes take the traced layout as specialization constants instead (the same values as
// the push block's; `ConePush::specialization` in src/passes/cone_trace.rs): llvmpipe runs the
// code of a branch under a lane mask whether or not a lane takes it, so with the layout tested at
// run time every sample paid for the fetches of every layout (isotropic, anisotropic, opacity
// alone, and the dynamic lattice's, with or without dynamic objects).
layout(constant_id = 0) const uint CONE_FACES = 6u;
layout(constant_id = 1) const uint CONE_OPACITY_ONLY = 0u;
layout(constant_id = 2) const uint CONE_DYNAMIC_FACES = 0u;
layout(constant_id = 3) const uint CONE_DYNAMIC_OPACITY_ONLY = 0u;
layout(constant_id = 4) const uint CONE_GATHER_RADIANCE = 1u;
layout(constant_id = 5) const uint CONE_PACKED_RADIANCE = 0u;
layout(constant_id = 6) const uint CONE_SKY = 0u;
#define cone_faces CONE_FACES
#define cone_opacity_only (CONE_OPACITY_ONLY != 0u)
#define cone_gather_radiance (CONE_GATHER_RADIANCE != 0u)
#define traced_dynamic_faces CONE_DYNAMIC_FACES
#define traced_dynamic_opacity_only (CONE_DYNAMIC_OPACITY_ONLY != 0u)
#define cone_packed_radiance (CONE_PACKED_RADIANCE != 0u)
#define cone_sky (CONE_SKY != 0u)
#else
#define cone_faces push.faces
#define cone_opacity_only (push.opacity_only != 0u)
#define cone_gather_radiance (push.gather_radiance != 0u)
#define traced_dynamic_faces push.dynamic_faces
#define traced_dynamic_opacity_only (push.dynamic_opacity_only != 0u)
#define cone_packed_radiance (push.packed_radiance != 0u)
#define cone_sky (push.sky != 0u)
#endif

#endif
