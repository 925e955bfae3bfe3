// Cone marching through the filtered voxels, for passes that include the structure's
// `sample_structure(p, level, leaf_level, direction)` (cone_octree.glsl or cone_dense.glsl:
// premultiplied value and opacity, seen along `direction`), with the dynamic objects' voxels
// composited in (traced.glsl). Distances are in leaf voxels; the
// grid spans [0, 2^leaf_level]^3.
//
// A cone of half-angle theta at distance t has diameter d = max(1, 2 t tan(theta)). It samples
// the level whose filter spans d: a level-L lookup averages a box of one level-L cell
// (v = 2^(leaf_level - L) voxels) around each corner of its lattice, whose corners lie half a
// cell apart, and blends the corners trilinearly, a kernel 2v wide (reaching
// VOXGI_CONE_KERNEL_REACH = 1 cell from its centre), so v = d / 2: mip m = log2(d) - 1 (level
// leaf_level - m, blending the two nearest levels), clamped to [VOXGI_CONE_FINEST_MIP,
// leaf_level]. Samples
// composite front to back, c += (1 - a) a_s c_s and a += (1 - a) a_s, with the sample's opacity
// corrected for the step length s relative to the sampled voxel size v: a_s = 1 - (1 - a)^(s/v).
// With clipped kernels (see sample_mip) the kernel may be narrower than d, near the surface the
// cone starts from and, for AO, near near_t; where even the finest would reach below the start
// surface, the cone takes no sample but probes the structure's leaf there (leaf_occupied,
// cone_octree.glsl / cone_dense.glsl) and stops on an occupied one above the surface's voxels
// (AO passes the leaf the cone starts in, and its march goes on where only the light stopped).
// A step is step_fraction * 2v, at least VOXGI_MIN_CONE_STEP_VOXELS, and samples at its far end;
// the march ends at VOXGI_CONE_OPACITY_STOP opacity, at max_t, past the volume's fringe (see
// outside_falloff), or after VOXGI_MAX_CONE_STEPS steps, whichever comes first. A cone that
// starts outside the volume sees nothing in it. Where it leaves the volume or reaches max_t,
// the transmittance left is what the sky is seen through (ConeResult::escaped).
#ifndef VOXGI_CONE
#define VOXGI_CONE

#include "traced.glsl"

struct ConeResult {
    vec3 radiance;          // what the cone sees (un-premultiplied values, composited)
    float opacity;          // accumulated over the whole march
    float near_opacity;     // accumulated up to near_t (for ambient occlusion)
    float near_weighted;    // the same with each occluder weighted by 1 - t / near_t, as seen
                            // through what lies in front of it (AO with distance falloff)
    float escaped;          // the transmittance left where the march went out of the volume or
                            // reached max_t (what the sky is seen through); 0 where it stopped
                            // on opacity or on the step cap
};

// A sample's opacity over a step of `ratio` sampled voxels; exact at 0 and 1.
float corrected_opacity(float opacity, float ratio) {
    if (!(ratio > 0.0) || !(opacity > 0.0)) {
        return 0.0;
    }
    return opacity >= 1.0 ? 1.0 : 1.0 - pow(1.0 - opacity, ratio);
}

// Premultiplied value and opacity at grid position p, at fractional mip m, seen along
// `direction`.
vec4 sample_cone(vec3 p, float mip, uint leaf_level, vec3 direction) {
    float coarse = ceil(mip);
    float fine = floor(mip);
    vec4 fine_value = sample_traced(p, leaf_level - uint(fine), leaf_level, direction);
    if (coarse == fine) {
        return fine_value;
    }
    vec4 coarse_value = sample_traced(p, leaf_level - uint(coarse), leaf_level, direction);
    return mix(fine_value, coarse_value, mip - fine);
}

// Distance along the unit `direction` from `origin` (inside the grid) to where it leaves
// [0, resolution]^3.
float volume_exit(vec3 origin, vec3 direction, float resolution) {
    bvec3 moving = greaterThanEqual(abs(direction), vec3(VOXGI_TRACE_MIN_DIRECTION));
    vec3 far_plane = mix(vec3(0.0), vec3(resolution), greaterThan(direction, vec3(0.0)));
    vec3 t = mix(vec3(3.0e38), (far_plane - origin) / mix(vec3(1.0), direction, moving), moving);
    return max(min(t.x, min(t.y, t.z)), 0.0);
}

// Where a cone starts and how its kernels are kept clear of what it must not see.
struct ConeStart {
    vec3 origin;          // grid position, already offset from the surface
    vec3 surface_normal;  // the surface's unit normal
    float height;         // how far the origin is from the surface along the normal, voxels
    bool clip_kernels;    // keep kernels above the surface and, for AO, inside near_t
};

// What a march needs to clip its kernels, computed once per cone.
struct ConeKernels {
    bool clip;
    float height;         // the origin's height above the start surface, less its voxels' thickness
    float rise;           // the cone's direction along the surface normal
    float normal_reach;   // how far a kernel of half-width 1 reaches along the normal
    float forward_reach;  // ... and along the cone
};

ConeKernels cone_kernels(ConeStart start, vec3 direction) {
    // An axis-aligned cube of half-width w reaches w * |u|_1 along a unit vector u.
    return ConeKernels(start.clip_kernels, start.height - VOXGI_CONE_SURFACE_THICKNESS,
                       dot(direction, start.surface_normal),
                       VOXGI_CONE_KERNEL_REACH * dot(abs(start.surface_normal), vec3(1.0)),
                       VOXGI_CONE_KERNEL_REACH * dot(abs(direction), vec3(1.0)));
}

// The widest lattice filter (2v) a sample at distance t can take and stay clear of the voxels of
// the surface the cone starts from: the kernel reaches VOXGI_CONE_KERNEL_REACH cells from its
// centre along each axis, and those voxels VOXGI_CONE_SURFACE_THICKNESS above the surface.
float surface_span(ConeKernels kernels, float t) {
    return 2.0 * max(kernels.height + t * kernels.rise, 0.0) / kernels.normal_reach;
}

// The widest lattice filter (2v) a clipped sample at distance t may take: clear of the start
// surface's voxels (surface_span) and, while end_t > 0, short of end_t.
float clear_span(ConeKernels kernels, float t, float end_t) {
    float clear = surface_span(kernels, t);
    if (end_t > 0.0) {
        clear = min(clear, 2.0 * max(end_t - t, 0.0) / kernels.forward_reach);
    }
    return clear;
}

// The width (2v, v the sampled cell) of the lattice filter a sample at distance t takes: the
// cone's diameter there, and with clipped kernels no wider than clear_span.
float kernel_span(ConeKernels kernels, float t, float tan_half_angle, float end_t) {
    float span = max(2.0 * t * tan_half_angle, 1.0);
    return kernels.clip ? min(span, clear_span(kernels, t, end_t)) : span;
}

// Whether even the finest kernel a sample at distance t can take reaches below the plane of the
// surface the cone starts from.
bool below_start_plane(ConeKernels kernels, float t) {
    float height = kernels.height + VOXGI_CONE_SURFACE_THICKNESS + t * kernels.rise;
    return height < exp2(VOXGI_CONE_FINEST_MIP) * kernels.normal_reach;
}

// The mip a sample at distance t takes: the cone's (log2 of half its diameter), and with clipped
// kernels no coarser than keeps it within clear_span, in whole levels: a fractional mip blends in
// the next coarser level, whose kernel reaches twice as far.
float sample_mip(ConeKernels kernels, float t, float tan_half_angle, float end_t) {
    float cone = log2(max(2.0 * t * tan_half_angle, 1.0)) - 1.0;
    if (!kernels.clip) {
        return cone;
    }
    return min(cone, floor(log2(max(clear_span(kernels, t, end_t), 1e-30)) - 1.0));
}

// The start of a cone `offset` voxels from the surface at `world` with unit normal `n`, its
// kernels unclipped (the diffuse pass clips them where FrameConstants::cone_flags says so).
ConeStart cone_start(FrameConstants frame, vec3 world, vec3 n, float offset) {
    return ConeStart(to_grid(frame, world) + n * offset, n, offset, false);
}

ConeResult march_cone(ConeStart start, vec3 direction, float tan_half_angle, float max_t, float near_t,
                      float step_fraction, uint leaf_level) {
    vec3 origin = start.origin;
    ConeResult result = ConeResult(vec3(0.0), 0.0, 0.0, 0.0, 0.0);
    float resolution = float(1u << leaf_level);
    if (any(lessThan(origin, vec3(0.0))) || any(greaterThan(origin, vec3(resolution)))) {
        result.escaped = 1.0;
        return result;  // starts outside the volume: sees nothing in it, only the sky
    }
    bool left_volume = false;
    bool near_done = !(near_t > 0.0);
    ConeKernels kernels = cone_kernels(start, direction);
    // One step ends exactly where the cone leaves the grid, so a wall on its boundary is
    // sampled where its lattice value is whole; the march then goes on through the fringe.
    float exit_t = volume_exit(origin, direction, resolution);
    float t = 0.0;
    // What AO has seen: the opacity, less the leaf the cone starts in (see the probe below).
    float occlusion = 0.0;
    for (uint i = 0u; i < VOXGI_MAX_CONE_STEPS; ++i) {
        bool occluded = near_done || occlusion >= VOXGI_CONE_OPACITY_STOP;
        if (!(t < max_t) || (result.opacity >= VOXGI_CONE_OPACITY_STOP && occluded)) {
            break;
        }
        // Each step samples at its far end, with the span there.
        float end_t = near_done ? 0.0 : near_t;
        float step_length = max(max(kernel_span(kernels, t, tan_half_angle, end_t), 1.0) * step_fraction,
                                VOXGI_MIN_CONE_STEP_VOXELS);
        float next_t = min(t + step_length, max_t);
        if (t < exit_t && next_t > exit_t) {
            next_t = exit_t;
        }
        step_length = next_t - t;
        if (kernels.clip && below_start_plane(kernels, next_t)) {
            // Even the finest kernel would reach below the start surface: the cone takes no
            // sample here (one counted the surface as its own occluder, and as a source of its
            // own light), but probes the leaf at the step's end: above the surface's voxels, an
            // occupied one is another surface (a crease's other wall), which stops the cone.
            vec3 q = origin + direction * next_t;
            float above = kernels.height + VOXGI_CONE_SURFACE_THICKNESS + next_t * kernels.rise;
            bool inside = all(greaterThanEqual(q, vec3(0.0))) && all(lessThan(q, vec3(resolution)));
            if (above > kernels.normal_reach && inside && leaf_occupied(q, leaf_level)) {
                // AO passes the leaf the cone starts in (a pixel beside a crease starts inside
                // the other wall's voxels, and every cone would stop there); the light does not.
                if (!near_done && any(notEqual(floor(q), floor(origin)))) {
                    result.near_weighted += (1.0 - occlusion) * max(1.0 - next_t / near_t, 0.0);
                    result.near_opacity = 1.0;
                    occlusion = 1.0;
                    near_done = true;
                }
                if (result.opacity < 1.0) {
                    vec4 s = sample_cone(q, VOXGI_CONE_FINEST_MIP, leaf_level, direction);
                    float a = clamp(s.a, 0.0, 1.0);
                    if (a > 0.0) {
                        result.radiance += (1.0 - result.opacity) * (s.rgb / a);
                    }
                    result.opacity = 1.0;
                }
                if (near_done) {
                    break;
                }
            }
            t = next_t;
            continue;
        }
        float mip = clamp(sample_mip(kernels, next_t, tan_half_angle, end_t), VOXGI_CONE_FINEST_MIP, float(leaf_level));
        float voxel = exp2(mip);
        // Before near_t the finest kernel may still reach past it: such a sample moves back
        // until its kernel ends at near_t (it still stands for the step).
        float sample_t = near_done || !kernels.clip ? next_t : clamp(near_t - kernels.forward_reach * voxel, t, next_t);
        vec3 p = origin + direction * sample_t;
        if (any(lessThan(p, vec3(-voxel))) || any(greaterThan(p, vec3(resolution + voxel)))) {
            left_volume = true;
            break;  // past the volume's fringe: nothing more to see in it
        }
        vec4 s = sample_cone(p, mip, leaf_level, direction);
        float opacity = clamp(s.a, 0.0, 1.0);
        float corrected = corrected_opacity(opacity, step_length / voxel);
        if (!near_done) {
            bool last = next_t >= near_t;
            float within = last ? corrected_opacity(opacity, (near_t - t) / voxel) : corrected;
            float falloff = max(1.0 - sample_t / near_t, 0.0);
            result.near_weighted += (1.0 - occlusion) * falloff * within;
            occlusion += (1.0 - occlusion) * within;
            if (last) {
                result.near_opacity = occlusion;
                near_done = true;
            }
        }
        if (opacity > 0.0) {
            result.radiance += (1.0 - result.opacity) * corrected * (s.rgb / opacity);
        }
        result.opacity += (1.0 - result.opacity) * corrected;
        t = next_t;
    }
    if (!near_done) {
        result.near_opacity = occlusion;
    }
    if (result.opacity < VOXGI_CONE_OPACITY_STOP && (left_volume || !(t < max_t))) {
        result.escaped = 1.0 - result.opacity;
    }
    return result;
}

#endif
