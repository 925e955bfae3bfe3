// A scene material as every pass that shades or voxelizes reads it. Twin of GpuMaterial in
// src/scene/gpu.rs, checked by tests/shaders.rs.
#ifndef VOXGI_MATERIAL
#define VOXGI_MATERIAL

struct GpuMaterial {
    vec4 base_color;       // linear RGBA factor
    vec4 emissive;         // linear RGB factor times KHR_materials_emissive_strength; w unused
    float alpha_cutoff;
    uint alpha_mode;       // VOXGI_ALPHA_OPAQUE or VOXGI_ALPHA_MASK
    float metallic;        // factors; the texture's blue and green channels multiply them
    float roughness;
};

#endif
