// Light injection (inject_light_octree.comp, inject_light_dense.comp): every texel of one light
// view that sees a surface adds the radiance that surface reflects, rho/pi * E, to the finest
// voxel holding it. Radiance is averaged by surface area: each texel stands for the area it
// covers on the surface (d^2 cos^3(off-axis) / cos(incidence) for perspective views,
// 1 / cos(incidence) for orthographic ones), so a voxel holds the area-weighted mean radiance of
// the lit surface inside it, whatever the map's resolution. Sums and weights accumulate as
// 64-bit fixed-point integers, whose sums do not depend on their order, so a pass with
// VOXGI_INJECT_TAKE_BACK
// takes a texel's contribution back out exactly, and one with VOXGI_INJECT_MARK_CHANGED grows
// the box of changed leaves that the radiance filter then limits itself to; the resolve pass
// divides.
#extension GL_GOOGLE_include_directive : require
#extension GL_KHR_shader_subgroup_ballot : require
#extension GL_KHR_shader_subgroup_arithmetic : require
#extension GL_EXT_shader_explicit_arithmetic_types_int64 : require
#extension GL_EXT_shader_atomic_int64 : require
#include "constants.glsl"
#include "lights.glsl"
#include "radiance_types.glsl"

layout(local_size_x = VOXGI_PIXEL_GROUP_EDGE, local_size_y = VOXGI_PIXEL_GROUP_EDGE) in;

layout(set = 0, binding = 0) uniform Lights { GpuLight lights[VOXGI_MAX_LIGHTS]; };
layout(set = 0, binding = 1) uniform Views { GpuLightView views[VOXGI_MAX_LIGHT_VIEWS]; };
layout(set = 0, binding = 2) uniform sampler2DArray light_depth;
layout(set = 0, binding = 3) uniform sampler2DArray light_normal;
layout(set = 0, binding = 4) uniform sampler2DArray light_base;
layout(set = 0, binding = 5) buffer Stats { InjectStats stats; };
layout(set = 0, binding = 6) buffer SumRed { uint64_t sum_red[]; };
layout(set = 0, binding = 7) buffer SumGreen { uint64_t sum_green[]; };
layout(set = 0, binding = 8) buffer SumBlue { uint64_t sum_blue[]; };
layout(set = 0, binding = 9) buffer SumWeight { uint64_t sum_weight[]; };

#ifdef VOXGI_STRUCTURE_OCTREE
#include "octree_types.glsl"
layout(set = 0, binding = 10) uniform State { OctreeState state; };  // see radiance_octree.glsl
// Every texel walks from the root to its leaf: child words through a texel buffer, which
// llvmpipe loads as one gather rather than lane by lane as it does an address.
layout(set = 0, binding = 11, r32ui) uniform readonly uimageBuffer child_word_texels;
#define VOXGI_CHILD_WORD_TEXELS
#include "octree_nodes.glsl"

// The accumulator slot of an occupied leaf voxel, or INVALID_NODE.
uint occupied_slot(ivec3 voxel) {
    uint node = find_cell(uvec3(voxel), push.leaf_level);
    if (node == INVALID_NODE || !node_occupied(node)) {
        return INVALID_NODE;
    }
    return node - state.levels[push.leaf_level].first_node;
}
layout(set = 0, binding = 12) buffer SumLobe { uint64_t sum_lobe[]; };
#else
layout(set = 0, binding = 10, r32ui) uniform readonly uimage3D occupancy;
layout(set = 0, binding = 11) buffer SumLobe { uint64_t sum_lobe[]; };

const uint INVALID_NODE = 0xffffffffu;

uint occupied_slot(ivec3 voxel) {
    uint word = imageLoad(occupancy, ivec3(voxel.x / int(VOXGI_OCCUPANCY_BITS_PER_WORD), voxel.yz)).x;
    if (((word >> uint(voxel.x % int(VOXGI_OCCUPANCY_BITS_PER_WORD))) & 1u) == 0u) {
        return INVALID_NODE;
    }
    uint n = 1u << push.leaf_level;
    return uint(voxel.x) + n * (uint(voxel.y) + n * uint(voxel.z));
}
#endif

const float PI = 3.14159265358979;

// `value` (of either sign: a lobe's components may be negative) in fixed-point units of
// `scale`, its size clamped to VOXGI_FIXED_SUM_TEXEL_LIMIT (the host's scales keep every
// contribution below it; `clamped` notes one that was not), in two's complement, negated for a
// pass that takes contributions back out (the sums wrap back exactly).
uint64_t fixed_point(float value, float scale, inout bool clamped) {
    float units = value * scale;
    clamped = clamped || abs(units) > VOXGI_FIXED_SUM_TEXEL_LIMIT;
    uint64_t q = uint64_t(min(abs(units), VOXGI_FIXED_SUM_TEXEL_LIMIT) + 0.5);
    bool negated = (units < 0.0) != ((push.flags & VOXGI_INJECT_TAKE_BACK) != 0u);
    return negated ? -q : q;
}

void main() {
    ivec2 texel = ivec2(gl_GlobalInvocationID.xy + push.first_texel);
    if (texel.x >= int(push.map_size) || texel.y >= int(push.map_size)) {
        return;
    }
    GpuLightView view = views[push.view];
    ivec3 at = ivec3(texel, int(push.view));
    float depth = texelFetch(light_depth, at, 0).r;
    bool sees_surface = depth > 0.0;
    // One atomic per subgroup, not per texel: every lit texel of the map would otherwise add to
    // the same word, which the device serializes.
    uint seeing = subgroupBallotBitCount(subgroupBallot(sees_surface));
    // A pass that takes contributions back out counts nothing: its texels were counted when
    // they went in.
    bool counts = (push.flags & VOXGI_INJECT_TAKE_BACK) == 0u;
    if (subgroupElect() && seeing != 0u && counts) {
        atomicAdd(stats.texels, seeing);
    }
    if (!sees_surface) {
        return;  // the light sees nothing here
    }
    vec2 ndc = (vec2(texel) + 0.5) / float(push.map_size) * 2.0 - 1.0;
    vec4 clip_point = view.inverse_view_proj * vec4(ndc, depth, 1.0);
    vec3 p = clip_point.xyz / clip_point.w;
    vec3 n = texelFetch(light_normal, at, 0).xyz;
    vec3 albedo = texelFetch(light_base, at, 0).rgb;

    vec3 grid = (p - push.grid_origin.xyz) / push.grid_origin.w;
    float resolution = float(1u << push.leaf_level);
    if (any(lessThan(grid, vec3(0.0))) || any(greaterThanEqual(grid, vec3(resolution)))) {
        if (counts) {
            atomicAdd(stats.outside_volume, 1u);
        }
        return;
    }
    // The surface point lies in a voxel its triangle touches; where rounding puts it just
    // outside, the voxel half a voxel into (or out of) the surface holds it.
    uint slot = INVALID_NODE;
    ivec3 voxel = ivec3(0);
    for (int attempt = 0; attempt < 3 && slot == INVALID_NODE; ++attempt) {
        vec3 candidate = grid - n * (attempt == 1 ? 0.5 : (attempt == 2 ? -0.5 : 0.0));
        voxel = ivec3(floor(candidate));
        if (all(greaterThanEqual(voxel, ivec3(0))) && all(lessThan(voxel, ivec3(int(resolution))))) {
            slot = occupied_slot(voxel);
        }
    }
    if (slot == INVALID_NODE) {
        if (counts) {
            atomicAdd(stats.missed_voxel, 1u);
        }
        return;
    }
    vec3 to_light;
    vec3 e = irradiance(lights[push.light], p, n, to_light);
    vec3 radiance = albedo / PI * e;
    float incidence = max(dot(n, to_light), VOXGI_INJECTION_MIN_COSINE);
    float weight = 1.0 / incidence;
    if (view.perspective != 0u) {
        vec3 offset = p - view.eye.xyz;
        float distance_squared = dot(offset, offset);
        float off_axis = dot(offset, view.forward.xyz) * inversesqrt(max(distance_squared, 1e-30));
        weight *= distance_squared * off_axis * off_axis * off_axis;
    }
    uint sum = push.sum_set * push.sum_stride + slot;
    // The lit-side lobe: the lit surface's normal weighted like its radiance (by the mean of
    // its channels), three sums per slot.
    bool lobes = (push.flags & VOXGI_RADIANCE_LIT_SIDE_LOBES) != 0u;
    vec3 lobe = n * (channel_mean(radiance) * weight);
    bool clamped = false;
    if (lobes) {
        for (uint axis = 0u; axis < 3u; ++axis) {
            atomicAdd(sum_lobe[3u * sum + axis], fixed_point(lobe[axis], push.sum_scale.x, clamped));
        }
    }
    atomicAdd(sum_red[sum], fixed_point(radiance.r * weight, push.sum_scale.x, clamped));
    atomicAdd(sum_green[sum], fixed_point(radiance.g * weight, push.sum_scale.x, clamped));
    atomicAdd(sum_blue[sum], fixed_point(radiance.b * weight, push.sum_scale.x, clamped));
    atomicAdd(sum_weight[sum], fixed_point(weight, push.sum_scale.y, clamped));
    if (clamped) {
        atomicAdd(stats.sums_clamped, 1u);
    }
    if ((push.flags & VOXGI_INJECT_MARK_CHANGED) != 0u) {
        // One box update per subgroup: every texel of the pass would contend for these words.
        uvec3 lo = subgroupMin(uvec3(voxel));
        uvec3 hi = subgroupMax(uvec3(voxel));
        if (subgroupElect()) {
            atomicMin(push.changed_box.at[0], lo.x);
            atomicMin(push.changed_box.at[1], lo.y);
            atomicMin(push.changed_box.at[2], lo.z);
            atomicMax(push.changed_box.at[3], hi.x);
            atomicMax(push.changed_box.at[4], hi.y);
            atomicMax(push.changed_box.at[5], hi.z);
        }
    }
}
