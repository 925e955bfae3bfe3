// Per-frame constants of the GI frame, shared by its passes. Twin of FrameConstants in
// src/gi/frame.rs, checked by tests/shaders.rs.
#ifndef VOXGI_FRAME
#define VOXGI_FRAME

struct FrameConstants {
    mat4 view_proj;          // world -> clip: reverse depth (1 at the near plane, 0 at infinity), y down
    mat4 inverse_view_proj;  // clip -> world
    vec4 camera_position;    // xyz; w: distance from the camera to the far side of the scene
    vec4 grid_origin;        // world position of the grid's minimum corner; w: voxel size
    uint width;
    uint height;
    uint leaf_level;         // log2 of the grid resolution
    uint light_count;
    float cone_offset;       // diffuse cones start this far along the normal, voxels
    float step_fraction;     // a cone step is this fraction of the cone's diameter
    float max_distance;      // how far cones travel, voxels
    float ao_radius;         // AO counts occluders closer than this, voxels
    uint cone_count;
    uint output_kind;        // VOXGI_FRAME_OUTPUT_*
    float exposure;          // linear multiplier applied before tone mapping
    float emission_scale;    // voxel emission is stored relative to this
    uint terms;              // VOXGI_FRAME_TERM_* bits: the final image's terms that are on
    uint voxel_level;        // the level the voxel view shows
    float radiance_scale;    // voxel radiance and G-buffer emission are stored multiplied by this
    uint cone_flags;         // VOXGI_FRAME_CONE_* bits
    float specular_offset;   // the specular cone starts this far along the normal, voxels
    float sky_scale;         // a sampled sky texel times this is the sky's radiance; 0: no sky
    uint orthographic;       // 1: parallel rays, each from its pixel on the near plane; 0: from the camera
    uint pad2;               // (std140 would give an array of two a 16-byte stride)
};

// A surface is there: reverse depth clears to 0 (infinitely far).
bool has_geometry(float depth) {
    return depth > 0.0;
}

// World position seen through the centre of pixel `pixel` at reverse depth `depth`.
vec3 world_position(FrameConstants frame, ivec2 pixel, float depth) {
    vec2 ndc = (vec2(pixel) + 0.5) / vec2(frame.width, frame.height) * 2.0 - 1.0;
    vec4 p = frame.inverse_view_proj * vec4(ndc, depth, 1.0);
    return p.xyz / p.w;
}

// Where the ray through the centre of pixel `pixel` starts: the camera, or (orthographic) the
// pixel's point on the near plane.
vec3 ray_origin(FrameConstants frame, ivec2 pixel) {
    return frame.orthographic != 0u ? world_position(frame, pixel, 1.0) : frame.camera_position.xyz;
}

// The unit direction of the ray through the centre of pixel `pixel` (any finite reverse depth
// lies on it).
vec3 view_direction(FrameConstants frame, ivec2 pixel) {
    return normalize(world_position(frame, pixel, 0.5) - ray_origin(frame, pixel));
}

// World position to grid units (leaf voxel (i, j, k) spans [i, i + 1] x [j, j + 1] x [k, k + 1]).
vec3 to_grid(FrameConstants frame, vec3 world) {
    return (world - frame.grid_origin.xyz) / frame.grid_origin.w;
}

// NaN, for pixels that see no geometry in linear outputs.
float not_a_number() {
    return uintBitsToFloat(0x7fc00000u);
}

#endif
