// A dense grid's sums (SumWords in src/passes/voxelize.rs): per voxel a record of 32-bit words,
// three per attribute (red, green, blue sums of its quantized contributions), read through a
// texel view of RGBA32UI elements, which an attribute's words may straddle (the buffer holds one
// spare element past them). A shader that binds such a view as `name` reads the three words at
// `first` with DENSE_SUMS(name, first). (A macro: GLSL passes an image to a function only with
// a format qualifier the parameter cannot carry.)
#ifndef VOXGI_DENSE_SUMS
#define VOXGI_DENSE_SUMS

// The three words at `first`, from the element they start in and the next.
uvec3 dense_sums_in(uvec4 lo, uvec4 hi, uint first) {
    uint w[8] = uint[8](lo.x, lo.y, lo.z, lo.w, hi.x, hi.y, hi.z, hi.w);
    uint at = first & 3u;
    return uvec3(w[at], w[at + 1u], w[at + 2u]);
}

#define DENSE_SUMS(sums, first) \
    dense_sums_in(imageLoad(sums, int((first) >> 2u)), imageLoad(sums, int((first) >> 2u) + 1), first)

#endif
