// The fringe of a level's corner lattice outside the grid (shared by cone_octree.glsl and
// cone_dense.glsl).
#ifndef VOXGI_LATTICE_FRINGE
#define VOXGI_LATTICE_FRINGE

// The lattice of level L extends one lattice spacing past the grid with values fading to zero
// (a lattice point there filters only empty cells outside the grid), so a lookup at p outside the
// grid is the lookup at the nearest point inside times this falloff. Cones march on until they
// are past that fringe, so walls on the grid's boundary are crossed as fully as inner ones.
float outside_falloff(vec3 p, float spacing, float resolution) {
    vec3 outside = max(vec3(0.0) - p, p - vec3(resolution));
    vec3 fade = clamp(1.0 - max(outside, vec3(0.0)) / spacing, 0.0, 1.0);
    return fade.x * fade.y * fade.z;
}

#endif
