// Voxelization of one triangle's pixel column, shared by the geometry-shader path
// (voxelize.frag, one fragment per pixel of the enlarged triangle) and the triangle-parallel
// compute path (voxelize.comp, one invocation per triangle looping over its pixels): covers
// every voxel of the column that the triangle touches, then accumulates the voxel's attributes:
// occupancy by atomic OR, attribute sums gated by a saturating CAS count, or
// (VOXGI_OUTPUT_DENSE_RUNNING_MEAN) a packed RGBA8 running mean per attribute.
#ifndef VOXGI_VOXELIZE_SURFACE
#define VOXGI_VOXELIZE_SURFACE
#include "tri_voxel.glsl"
#include "quantize.glsl"

layout(set = 0, binding = 0) uniform Params { VoxelizeParams params; };
layout(set = 0, binding = 2) buffer Stats { VoxelizeStats stats; };
layout(set = 0, binding = 3, r32ui) uniform coherent uimage3D occupancy;
layout(set = 0, binding = 4, r32ui) uniform coherent uimage3D fragment_count;
// VOXGI_OUTPUT_DENSE_RUNNING_MEAN: each attribute's packed running mean (albedo, normal,
// emission). Exact sums (VOXGI_OUTPUT_DENSE) are the records at params.surface_sums and
// params.emission_sums.
layout(set = 0, binding = 5, r32ui) uniform coherent uimage3D running_mean[3];

layout(set = 1, binding = 0) uniform sampler2D base_color_texture;
layout(set = 1, binding = 1) uniform sampler2D emissive_texture;

// Widening of the plane's depth range, in voxels, so that rounding never loses a candidate;
// candidates it adds are rejected by the exact test.
const float DEPTH_RANGE_EPSILON = 1.0 / 256.0;

// Barycentric coordinates of the point of the triangle nearest (in the projected plane) to p.
vec3 clamped_barycentrics(VoxelTriangle t, vec2 p) {
    vec2 a = t.position[0].xy, b = t.position[1].xy, c = t.position[2].xy;
    float area = cross2(b - a, c - a);
    vec3 w = vec3(cross2(b - p, c - p), cross2(c - p, a - p), cross2(a - p, b - p)) / area;
    w = max(w, vec3(0.0));
    return w / max(w.x + w.y + w.z, 1e-20);
}

// Mip level at which one texel matches one voxel of surface.
float lod_for(VoxelTriangle t, ivec2 texture_size) {
    float texels_per_voxel = t.uv_area_per_grid_area * float(texture_size.x) * float(texture_size.y);
    return 0.5 * log2(max(texels_per_voxel, 1e-20));
}

// What claim_contribution found.
const uint CLAIMED_FIRST = 0u;  // the count went from 0 to 1: the voxel's first contribution
const uint CLAIMED = 1u;        // a later contribution
const uint NOT_CLAIMED = 2u;    // dropped: the count was saturated, or every attempt lost

// Counts a contribution to `voxel` by a bounded compare-and-swap loop, saturating at
// VOXGI_COUNT_LIMIT (below which no channel sum overflows its 32 bits).
uint claim_contribution(ivec3 voxel) {
    uint expected = imageLoad(fragment_count, voxel).x;
    for (uint attempt = 0u; attempt < VOXGI_MAX_CAS_ATTEMPTS; ++attempt) {
        if (expected >= VOXGI_COUNT_LIMIT) {
            atomicAdd(stats.count_saturated, 1u);
            return NOT_CLAIMED;
        }
        uint seen = imageAtomicCompSwap(fragment_count, voxel, expected, expected + 1u);
        if (seen == expected) {
            return expected == 0u ? CLAIMED_FIRST : CLAIMED;
        }
        expected = seen;
    }
    atomicAdd(stats.cas_exhausted, 1u);
    return NOT_CLAIMED;
}

// Adds two sums at word `first` (even) of `words` with one 64-bit add: below the count limit
// neither 32-bit sum carries into the other.
void add_pair(UintArray words, uint first, uvec2 values) {
    atomicAdd(Uint64Array(uint64_t(words) + 4ul * first).at[0], packUint2x32(values));
}

// Adds one attribute's quantized RGB value to the three sums at word 3 slot of a record of one
// attribute: the two that share an aligned 64-bit word by one add (an even slot's red and
// green, an odd one's green and blue), the third alone.
void add_rgb(UintArray words, uint slot, uvec3 q) {
    bool odd = (slot & 1u) != 0u;
    add_pair(words, 3u * slot + (odd ? 1u : 0u), odd ? q.yz : q.xy);
    atomicAdd(words.at[odd ? 3u * slot : 3u * slot + 2u], odd ? q.x : q.z);
}

uvec3 quantize_rgb(vec3 unit_value) {
    return uvec3(quantize(unit_value.x), quantize(unit_value.y), quantize(unit_value.z));
}

// Adds a contribution's quantized attributes to the sums of `voxel`. Albedo and normal share a
// record, so with both its six words at 6 slot take three 64-bit adds; emission, and albedo or
// normal alone, take two atomics (add_rgb), not three. On lavapipe the adds were most of the
// dense voxelization's attribute cost, and one record keeps them to about one cache line.
void add_sums(ivec3 voxel, uint flags, vec3 albedo, vec3 normal, vec3 emission) {
    uint n = params.resolution;
    uint slot = uint(voxel.x) + n * (uint(voxel.y) + n * uint(voxel.z));
    bool has_albedo = (flags & VOXGI_ATTRIBUTE_ALBEDO) != 0u;
    bool has_normal = (flags & VOXGI_ATTRIBUTE_NORMAL) != 0u;
    uvec3 a = quantize_rgb(albedo);
    uvec3 m = quantize_rgb(normal * 0.5 + 0.5);
    if (has_albedo && has_normal) {
        add_pair(params.surface_sums, 6u * slot, a.xy);
        add_pair(params.surface_sums, 6u * slot + 2u, uvec2(a.z, m.x));
        add_pair(params.surface_sums, 6u * slot + 4u, m.yz);
    } else if (has_albedo || has_normal) {
        add_rgb(params.surface_sums, slot, has_albedo ? a : m);
    }
    if ((flags & VOXGI_ATTRIBUTE_EMISSION) != 0u) {
        add_rgb(params.emission_sums, slot, quantize_rgb(emission));
    }
}

// The running mean of the published compare-and-swap listing, made correct: the loop is bounded
// (VOXGI_MAX_CAS_ATTEMPTS, exhaustion counted), the count saturates at
// VOXGI_RUNNING_MEAN_COUNT_LIMIT instead of wrapping into the colour, and the rounding is
// explicit: each update stores round(255 * (mean * count + value) / (count + 1)) per channel
// from the unpacked 8-bit mean, so the result is the mean of the first 255 contributions in
// arrival order up to the accumulated rounding (a contribution whose share is below half a step
// no longer moves it).
void add_running_mean(int which, ivec3 voxel, vec3 unit_value) {
    uint expected = imageLoad(running_mean[which], voxel).x;
    vec3 value = clamp(unit_value, 0.0, 1.0);
    for (uint attempt = 0u; attempt < VOXGI_MAX_CAS_ATTEMPTS; ++attempt) {
        uint count = expected >> 24u;
        if (count >= VOXGI_RUNNING_MEAN_COUNT_LIMIT) {
            atomicAdd(stats.count_saturated, 1u);
            return;
        }
        vec3 mean = vec3(uvec3(expected, expected >> 8u, expected >> 16u) & 0xffu) / 255.0;
        vec3 updated = (mean * float(count) + value) / float(count + 1u);
        uvec3 q = uvec3(round(clamp(updated, 0.0, 1.0) * 255.0));
        uint desired = q.x | (q.y << 8u) | (q.z << 16u) | ((count + 1u) << 24u);
        uint seen = imageAtomicCompSwap(running_mean[which], voxel, expected, desired);
        if (seen == expected) {
            return;
        }
        expected = seen;
    }
    atomicAdd(stats.cas_exhausted, 1u);
}

// Occupancy bits run along x, so a column along x (dominant axis 0) has all its voxels in one
// word or two: sets the bits `covered` marks (bit j: voxel first + j along x) together.
void mark_column_along_x(ivec2 pixel, int first, uint covered) {
    int word = first / int(VOXGI_OCCUPANCY_BITS_PER_WORD);
    uint shift = uint(first % int(VOXGI_OCCUPANCY_BITS_PER_WORD));
    uint low = covered << shift;
    uint high = shift == 0u ? 0u : covered >> (VOXGI_OCCUPANCY_BITS_PER_WORD - shift);
    if (low != 0u) {
        imageAtomicOr(occupancy, ivec3(word, pixel), low);
    }
    if (high != 0u) {
        imageAtomicOr(occupancy, ivec3(word + 1, pixel), high);
    }
}

// Whether triangle `t` touches pixel column `pixel` (its lower corner, in the axis frame) at
// all: the depth-independent part of the exact test.
bool touches_column(VoxelTriangle t, vec2 pixel) {
    // Clip the enlarged triangle to its own box: the pixel square must touch the box.
    if (pixel.x + 1.0 < t.bounds.x || pixel.x > t.bounds.z
        || pixel.y + 1.0 < t.bounds.y || pixel.y > t.bounds.w) {
        return false;
    }
    vec3 p0 = t.position[0], p1 = t.position[1], p2 = t.position[2];
    vec3 n = cross(p1 - p0, p2 - p0);
    vec3 pixel_centre = vec3(pixel + 0.5, 0.0);
    // False inside the enlarged triangle only.
    return touches_pixel(p0 - pixel_centre, p1 - pixel_centre, p2 - pixel_centre, n, VOXELIZE_MODE == VOXGI_MODE_THIN);
}

// The voxels of a column that `t` touches (touches_column) and their attributes, for
// material `material`.
void voxelize_touched_column(VoxelTriangle t, VoxelMaterial material, vec2 pixel) {
    vec3 p0 = t.position[0], p1 = t.position[1], p2 = t.position[2];
    vec3 n = cross(p1 - p0, p2 - p0);  // |n.z| is the largest component: the dominant axis
    vec2 centre = pixel + 0.5;
    bool thin = VOXELIZE_MODE == VOXGI_MODE_THIN;
    vec2 depth_slope = -n.xy / n.z;
    float depth_at_centre = p0.z + dot(depth_slope, centre - p0.xy);
    float half_span = 0.5 * (abs(depth_slope.x) + abs(depth_slope.y));
    float depth_lo = max(depth_at_centre - half_span, min(p0.z, min(p1.z, p2.z))) - DEPTH_RANGE_EPSILON;
    float depth_hi = min(depth_at_centre + half_span, max(p0.z, max(p1.z, p2.z))) + DEPTH_RANGE_EPSILON;
    int last_index = int(params.resolution) - 1;
    int first = max(int(ceil(depth_lo)) - 1, 0);
    int last = min(int(floor(depth_hi)), last_index);
    if (last - first + 1 > int(VOXGI_MAX_COLUMN_VOXELS)) {
        atomicAdd(stats.column_overflows, 1u);
        last = first + int(VOXGI_MAX_COLUMN_VOXELS) - 1;
    }

    // The surface point this pixel samples: the same for every voxel of its column.
    uint flags = VOXELIZE_ATTRIBUTES;
    vec3 w = clamped_barycentrics(t, centre);
    vec2 uv = w.x * t.uv[0] + w.y * t.uv[1] + w.z * t.uv[2];
    vec4 albedo = material.base_color;
    if (material.alpha_mode == VOXGI_ALPHA_MASK || (flags & VOXGI_ATTRIBUTE_ALBEDO) != 0u) {
        albedo *= textureLod(base_color_texture, uv, lod_for(t, textureSize(base_color_texture, 0)));
    }
    if (material.alpha_mode == VOXGI_ALPHA_MASK && albedo.a < material.alpha_cutoff) {
        return;
    }
    vec3 normal = vec3(0.0);
    if ((flags & VOXGI_ATTRIBUTE_NORMAL) != 0u) {
        normal = w.x * t.normal[0] + w.y * t.normal[1] + w.z * t.normal[2];
        if (!(dot(normal, normal) > 1e-12)) {
            // No usable vertex normal: the geometric one, back in the grid frame.
            normal = from_axis_frame(n, t.axis);
        }
        normal = normalize(normal);
    }
    vec3 emission = vec3(0.0);
    if ((flags & VOXGI_ATTRIBUTE_EMISSION) != 0u) {
        vec3 texel = textureLod(emissive_texture, uv, lod_for(t, textureSize(emissive_texture, 0))).rgb;
        emission = material.emissive * texel / params.emission_scale;
    }

    // The voxels of the column the triangle touches, one bit each from `first`.
    uint covered = 0u;
    for (int k = first; k <= last; ++k) {
        vec3 voxel_centre = vec3(centre, float(k) + 0.5);
        if (touches_voxel_in_column(p0 - voxel_centre, p1 - voxel_centre, p2 - voxel_centre, n, thin)) {
            covered |= 1u << uint(k - first);
        }
    }
    if (covered == 0u) {
        return;
    }
    if (VOXELIZE_OUTPUT == VOXGI_OUTPUT_FRAGMENTS) {
        // One reservation per column, not per voxel: the fragment counter is the one word every
        // invocation of the pass contends for.
        // A record's words for attributes the grid does not accumulate stay unwritten: the
        // octree reads only those it accumulates (llvmpipe stores an addressed word lane by
        // lane, and the GI frame's build keeps none but the position and, with emitters,
        // emission).
        uint slot = atomicAdd(stats.fragment_count, uint(bitCount(covered)));
        uint albedo_word = pack_rgba8(vec4(albedo.rgb, 1.0));
        uint normal_word = pack_rgba8(vec4(normal * 0.5 + 0.5, 0.0));
        uint emission_word = pack_rgba8(vec4(emission, 0.0));
        for (uint rest = covered; rest != 0u; rest &= rest - 1u, ++slot) {
            if (slot < params.fragment_capacity) {
                uvec3 p = uvec3(from_axis_frame(ivec3(ivec2(pixel), first + findLSB(rest)), t.axis));
                params.fragments.at[slot].position =
                    p.x | (p.y << VOXGI_FRAGMENT_POSITION_BITS) | (p.z << (2u * VOXGI_FRAGMENT_POSITION_BITS));
                if ((flags & VOXGI_ATTRIBUTE_ALBEDO) != 0u) {
                    params.fragments.at[slot].albedo = albedo_word;
                }
                if ((flags & VOXGI_ATTRIBUTE_NORMAL) != 0u) {
                    params.fragments.at[slot].normal = normal_word;
                }
                if ((flags & VOXGI_ATTRIBUTE_EMISSION) != 0u) {
                    params.fragments.at[slot].emission = emission_word;
                }
            }
        }
        return;
    }
    bool along_x = t.axis == 0u;
    if (along_x) {
        mark_column_along_x(ivec2(pixel), first, covered);
        if (flags == 0u) {
            return;
        }
    }
    // With a count, only the voxel's first contribution sets its occupancy bit: a count above
    // 0 means the one that took it from 0 did (a contribution that found the count saturated,
    // or lost every attempt, lost to others that claimed it).
    bool counted = VOXELIZE_OUTPUT == VOXGI_OUTPUT_DENSE && flags != 0u;
    for (uint rest = covered; rest != 0u; rest &= rest - 1u) {
        ivec3 voxel = from_axis_frame(ivec3(ivec2(pixel), first + findLSB(rest)), t.axis);
        uint claim = counted ? claim_contribution(voxel) : NOT_CLAIMED;
        if (!along_x && (!counted || claim == CLAIMED_FIRST)) {
            imageAtomicOr(occupancy, ivec3(voxel.x / int(VOXGI_OCCUPANCY_BITS_PER_WORD), voxel.yz),
                          1u << uint(voxel.x % int(VOXGI_OCCUPANCY_BITS_PER_WORD)));
        }
        if (VOXELIZE_OUTPUT == VOXGI_OUTPUT_DENSE_RUNNING_MEAN) {
            if ((flags & VOXGI_ATTRIBUTE_ALBEDO) != 0u) {
                add_running_mean(0, voxel, albedo.rgb);
            }
            if ((flags & VOXGI_ATTRIBUTE_NORMAL) != 0u) {
                add_running_mean(1, voxel, normal * 0.5 + 0.5);
            }
            if ((flags & VOXGI_ATTRIBUTE_EMISSION) != 0u) {
                add_running_mean(2, voxel, emission);
            }
            continue;
        }
        if (claim == NOT_CLAIMED) {
            continue;
        }
        add_sums(voxel, flags, albedo.rgb, normal, emission);
    }
}

// The voxels of pixel column `pixel` that triangle `t` of material `material` touches, and
// their attributes.
void voxelize_column(VoxelTriangle t, VoxelMaterial material, vec2 pixel) {
    if (touches_column(t, pixel)) {
        voxelize_touched_column(t, material, pixel);
    }
}

// Column i of a walk in row order over a box `width` columns wide whose first column is `lo`.
// The division runs in f32: llvmpipe divides integers lane by lane, and this index is computed
// for every column the compute paths visit. Exact while i + 0.5 < 2^22 (the product's relative
// error, below 2^-23, stays under the 0.5 / width margin of (i + 0.5) / width to the nearest
// integer); boxes are at most (MAX_COMPUTED_SIDE + 2)^2 columns (src/gpu_constants.rs).
ivec2 walk_column(int i, ivec2 lo, int width, float inverse_width) {
    int row = int((float(i) + 0.5) * inverse_width);
    return lo + ivec2(i - row * width, row);
}

// The compute paths' walk over the box of pixel columns from `lo` to `hi`, in row order:
// columns start, start + stride, ... First the cheap 2D test marks, 32 columns at a time, those
// the triangle touches, then the rest of the work runs on the marked ones only, so a SIMD
// vector runs that work as often as its lanes' touched columns need rather than as often as
// their boxes' areas (about twice as many for small triangles).
void voxelize_columns(VoxelTriangle t, VoxelMaterial material, ivec2 lo, ivec2 hi, int start, int stride) {
    int width = hi.x - lo.x + 1;
    int count = width * (hi.y - lo.y + 1);
    float inverse_width = 1.0 / float(width);
    for (int base = start; base < count; base += 32 * stride) {
        uint touched = 0u;
        for (int j = 0; j < 32 && base + j * stride < count; j += 4) {
            for (int u = 0; u < 4; ++u) {
                int i = base + (j + u) * stride;
                if (i < count && touches_column(t, vec2(walk_column(i, lo, width, inverse_width)))) {
                    touched |= 1u << uint(j + u);
                }
            }
        }
        for (; touched != 0u; touched &= touched - 1u) {
            ivec2 column = walk_column(base + findLSB(touched) * stride, lo, width, inverse_width);
            voxelize_touched_column(t, material, vec2(column));
        }
    }
}

#endif
