// Fills one face of one level of a dense lattice atlas (dense_lattice.glsl): each lattice point
// filters the 8 cells of the level below around it (composited along the face for directional
// values, averaged for isotropic ones), cells outside the grid empty, or with LATTICE_CLAMPED
// the nearest inside it along every axis but the face's. The cells come from the leaves for the
// level just above them, else from the face's cell pyramid.
// The includer defines LATTICE_FORMAT (the images' format qualifier), `vec4 leaf_value(ivec3)`
// and `vec4 stored_value(vec4 texel)`, the value a texel of the cell images stands for.
#extension GL_GOOGLE_include_directive : require
#include "constants.glsl"
#include "radiance_types.glsl"
#include "dense_lattice.glsl"

layout(set = 0, binding = 1, LATTICE_FORMAT) uniform readonly image3D cells;    // the level below (a face pyramid level)
layout(set = 0, binding = 2, LATTICE_FORMAT) uniform writeonly image3D lattice;  // the atlas

layout(local_size_x = 4, local_size_y = 4, local_size_z = 4) in;

// How many faces the lattice holds and the one this pipeline fills: constants, so that the
// filter's indices into the 8 children are constants and the children stay in registers
// (indexed at run time, llvmpipe keeps the array in memory: a face of the dynamic ball's 17^3
// radiance lattice took 9.7 against 2.9 ms so).
layout(constant_id = 0) const uint LATTICE_FACES = 6u;
layout(constant_id = 1) const uint LATTICE_FACE = 0u;
// Whether the level below is the leaves (the finest lattice level, most of the points): a
// constant, because llvmpipe runs both sides of a branch, so a run-time choice loaded every
// child from both the leaves and the cell images.
layout(constant_id = 2) const bool LATTICE_FROM_LEAVES = false;

// Whether the grid's boundary is the scene's (the static grid): a lattice point on it then
// filters the cells inside the grid alone along every axis but its face's (each cell outside
// takes the nearest inside it), where a dynamic objects' region is surrounded by other space,
// empty here.
layout(constant_id = 3) const bool LATTICE_CLAMPED = false;

vec4 cell_value(ivec3 cell, uint level) {
    if (LATTICE_CLAMPED) {
        int keep = filtered_axis(LATTICE_FACE, LATTICE_FACES);
        ivec3 inside = clamp(cell, ivec3(0), ivec3((1 << level) - 1));
        cell = ivec3(keep == 0 ? cell.x : inside.x, keep == 1 ? cell.y : inside.y, keep == 2 ? cell.z : inside.z);
    }
    if (any(lessThan(cell, ivec3(0))) || any(greaterThanEqual(cell, ivec3(1 << level)))) {
        return vec4(0.0);
    }
    return LATTICE_FROM_LEAVES ? leaf_value(cell) : stored_value(imageLoad(cells, cell));
}

void main() {
    ivec3 point = ivec3(gl_GlobalInvocationID);
    if (any(greaterThanEqual(point, ivec3(lattice_points(push.level))))) {
        return;
    }
    uint below = push.level + 1u;
    vec4 children[8];
    for (int c = 0; c < 8; ++c) {
        children[c] = cell_value(point - 1 + ivec3(c & 1, (c >> 1) & 1, c >> 2), below);
    }
    vec4 value = filter_children(children, LATTICE_FACE, LATTICE_FACES);
    imageStore(lattice, lattice_origin(LATTICE_FACE, push.level, push.leaf_level) + point, value);
}
