// Push constants of the cone passes (cone_diffuse_body.glsl, cone_specular_body.glsl); twin of
// `ConePush` in src/passes/cone_trace.rs.
#ifndef VOXGI_CONE_PUSH
#define VOXGI_CONE_PUSH
#include "device_arrays.glsl"

layout(push_constant) uniform ConePush {
    uint gather_radiance;  // diffuse: 0 AO only (voxel_texture holds opacity), 1 AO and indirect
                           // light; the specular cone always gathers radiance
    uint faces;            // directions of the traced structure (see cone_octree / cone_dense)
    uint opacity_only;     // 1: the traced image holds directional opacity alone (dense: six
                           // faces, in red; octree: x, y, z in red, green, blue)
    uint dynamic_faces;    // directions of the dynamic objects' lattice; 0: the scene has none
    uint dynamic_opacity_only;  // 1: that lattice holds opacity alone, in red
    uint dynamic_shift;    // the dynamic grid is 2^this times coarser than the static one
    uint pad1;
    uint pad2;
    UintArray nodes;       // the octree's child words (octree variants only; see octree_nodes.glsl)
} push;

#define cone_faces push.faces
#define cone_opacity_only (push.opacity_only != 0u)

#endif
