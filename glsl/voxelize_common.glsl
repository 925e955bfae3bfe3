// Interface shared by the voxelization stages. Every struct here has a #[repr(C)] twin in
// src/passes/voxelize.rs; tests/gpu_layout.rs compares their offsets through SPIR-V reflection.
#extension GL_GOOGLE_include_directive : require
#include "constants.glsl"
#include "voxel_types.glsl"
#include "device_arrays.glsl"
#include "material.glsl"

struct VoxelizeParams {
    uint resolution;       // voxels along each axis of the cubic grid
    uint mode;             // VOXGI_MODE_CONSERVATIVE or VOXGI_MODE_THIN
    uint attribute_flags;  // VOXGI_ATTRIBUTE_* bits: which sums are accumulated
    float emission_scale;  // emission is stored relative to this (the scene's brightest emitter)
    uint output_kind;      // VOXGI_OUTPUT_DENSE or VOXGI_OUTPUT_FRAGMENTS
    uint fragment_capacity;  // records the fragment list holds; later ones are only counted
    FragmentArray fragments; // the fragment list (VOXGI_OUTPUT_FRAGMENTS only)
};

layout(push_constant) uniform VoxelizePush {
    mat4 model_to_grid;    // node transform followed by world-to-grid
    vec4 normal_to_world[3];  // columns of the inverse-transpose of the node transform
    uint material_index;
    uint pad0;
    uint pad1;
    uint pad2;
} push;

// The projection frame of a dominant axis: xy is the rasterised plane, z the depth.
vec3 to_axis_frame(vec3 p, uint axis) {
    return axis == 0u ? p.yzx : (axis == 1u ? p.zxy : p);
}

ivec3 from_axis_frame(ivec3 p, uint axis) {
    return axis == 0u ? p.zxy : (axis == 1u ? p.yzx : p);
}

vec3 from_axis_frame(vec3 p, uint axis) {
    return axis == 0u ? p.zxy : (axis == 1u ? p.yzx : p);
}
