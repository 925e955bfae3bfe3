// The dense grid's lattice atlas: for every level L below the leaves, the values at the corners
// of its lattice (spacing one level-(L+1) cell: (2^(L+1) + 1)^3 points), each the filtered value
// of a level-L cell centred there, like the octree's bricks but shared between cells. One 3D
// image holds them all: face f's lattice of level L starts at x = f * (2^leaf_level + 1),
// z = 2^(L+1) - 2 + L. A lookup is then one trilinear fetch, as in a brick.
#ifndef VOXGI_DENSE_LATTICE
#define VOXGI_DENSE_LATTICE

// Points along each axis of level `level`'s lattice.
int lattice_points(uint level) {
    return (1 << (level + 1u)) + 1;
}

// Where face `face`'s lattice of level `level` starts in the atlas.
ivec3 lattice_origin(uint face, uint level, uint leaf_level) {
    int z = (1 << (level + 1u)) - 2 + int(level);
    return ivec3(int(face) * ((1 << leaf_level) + 1), 0, z);
}

#endif
