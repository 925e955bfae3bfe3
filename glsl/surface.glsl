// What the rasterising passes read of a surface at a fragment: textured base colour with its
// alpha mask, and the normal to shade with.
#ifndef VOXGI_SURFACE
#define VOXGI_SURFACE

// The interpolated vertex normal, or the geometric one where the mesh has none; unit length,
// flipped to face `towards` (surfaces are two-sided). The geometric normal comes from screen
// derivatives, so call this in uniform control flow.
vec3 facing_normal(vec3 interpolated, vec3 world, vec3 towards) {
    vec3 geometric = cross(dFdx(world), dFdy(world));
    vec3 n = dot(interpolated, interpolated) > 1e-12 ? interpolated : geometric;
    n = dot(n, n) > 0.0 ? normalize(n) : vec3(0.0, 0.0, 1.0);
    return dot(n, towards) < 0.0 ? -n : n;
}

// Texels an alpha-masked material cuts away.
bool masked_out(GpuMaterial material, float alpha) {
    return material.alpha_mode == VOXGI_ALPHA_MASK && alpha < material.alpha_cutoff;
}

#endif
