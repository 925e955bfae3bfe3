// Direct diffuse light at every G-buffer pixel: the Lambertian radiance rho/pi * E of every
// light's shadowed irradiance (conventions in lights.glsl), for direct_light.comp (shadow maps)
// and, with VOXGI_SOFT_SHADOWS, direct_light_soft_octree.comp / direct_light_soft_dense.comp:
// there a light with a size (GpuLight::size) is shadowed by the transmittance of a cone through
// the voxels' opacity instead, from the surface towards the light with the half-angle the light
// subtends (half a sun's angular diameter, asin(r / d) for a sphere of radius r at distance d),
// ending at the sphere or past the volume. A light of no size keeps its shadow map.
#extension GL_GOOGLE_include_directive : require
#include "constants.glsl"
#include "frame.glsl"
#include "lights.glsl"

layout(local_size_x = VOXGI_PIXEL_GROUP_EDGE, local_size_y = VOXGI_PIXEL_GROUP_EDGE) in;

layout(set = 0, binding = 0) uniform Frame { FrameConstants frame; };
layout(set = 0, binding = 1) uniform Lights { GpuLight lights[VOXGI_MAX_LIGHTS]; };
layout(set = 0, binding = 2) uniform Views { GpuLightView views[VOXGI_MAX_LIGHT_VIEWS]; };
layout(set = 0, binding = 3) uniform sampler2D depth_texture;
layout(set = 0, binding = 4) uniform sampler2D normal_texture;
layout(set = 0, binding = 5) uniform sampler2D base_texture;
layout(set = 0, binding = 6) uniform sampler2DArrayShadow shadow_maps;

#include "shadow.glsl"

#ifdef VOXGI_SOFT_SHADOWS
// The traced structure's bindings in the cone passes' order (TracedStructure::bind in
// src/passes/cone_trace.rs): the opacity, this pass's output, the dynamic objects' lattice, the
// opacity bricks of packed radiance, the dense grid's occupancy, the sky (unused here).
#define VOXGI_CONE_SPECIALIZED
#include "cone_push.glsl"
layout(set = 0, binding = 7) uniform sampler3D voxel_texture;
layout(set = 0, binding = 8, rgba32f) uniform writeonly image2D direct_image;
layout(set = 0, binding = 9) uniform sampler3D dynamic_texture;
layout(set = 0, binding = 10) uniform sampler3D packed_opacity_texture;
#ifdef VOXGI_STRUCTURE_OCTREE
#include "cone_octree.glsl"
#else
#define VOXGI_CONE_OCCUPANCY_BINDING 11
#include "cone_dense.glsl"
#endif
#include "cone.glsl"
#include "cone_above.glsl"

// The transmittance of a shadow cone of `tan_half_angle` from `start` along `direction`, to max_t
// voxels. Opacity here is the share of the cone's cross-section an occluder covers, not a
// density: a run of samples above VOXGI_SHADOW_CONE_GAP_OPACITY is one occluder, which passes
// one minus its largest sample, and separate occluders multiply. (Compositing every sample, as
// march_cone does, counts an occluder once per voxel of its depth: a slab three voxels thick that
// covers half the cone let 0.3 through, not 0.5.) Kernels are clipped above the start surface
// as for the diffuse cones; where even the finest would reach below it, the cone probes the leaf
// at each step's end and an occupied one above the surface's voxels stops it.
float shadow_transmittance(ConeStart start, vec3 direction, float tan_half_angle, float max_t, uint leaf_level) {
    vec3 origin = start.origin;
    float resolution = float(1u << leaf_level);
    if (any(lessThan(origin, vec3(0.0))) || any(greaterThan(origin, vec3(resolution)))) {
        return 1.0;  // starts outside the volume: nothing in it
    }
    ConeKernels kernels = cone_kernels(start, direction);
    float passed = 1.0;    // through the occluders behind
    float occluder = 0.0;  // the largest opacity of the one the cone is in
    float t = 0.0;
    for (uint i = 0u; i < VOXGI_MAX_CONE_STEPS; ++i) {
        if (!(t < max_t) || passed * (1.0 - occluder) <= 1.0 - VOXGI_CONE_OPACITY_STOP) {
            break;
        }
        float span = max(kernel_span(kernels, t, tan_half_angle, 0.0), 1.0);
        float next_t = min(t + max(span * VOXGI_SHADOW_CONE_STEP, VOXGI_MIN_CONE_STEP_VOXELS), max_t);
        vec3 q = origin + direction * next_t;
        t = next_t;
        if (below_start_plane(kernels, next_t)) {
            float above = kernels.height + VOXGI_CONE_SURFACE_THICKNESS + next_t * kernels.rise;
            bool inside = all(greaterThanEqual(q, vec3(0.0))) && all(lessThan(q, vec3(resolution)));
            if (above > kernels.normal_reach && inside && leaf_occupied(q, leaf_level)) {
                return 0.0;
            }
            continue;
        }
        float mip = clamp(sample_mip(kernels, next_t, tan_half_angle, 0.0), VOXGI_CONE_FINEST_MIP, float(leaf_level));
        float voxel = exp2(mip);
        if (any(lessThan(q, vec3(-voxel))) || any(greaterThan(q, vec3(resolution + voxel)))) {
            break;  // past the volume's fringe
        }
        float opacity = clamp(sample_cone(q, mip, leaf_level, direction).a, 0.0, 1.0);
        if (opacity > VOXGI_SHADOW_CONE_GAP_OPACITY) {
            occluder = max(occluder, opacity);
        } else {
            passed *= 1.0 - occluder;
            occluder = 0.0;
        }
    }
    return passed * (1.0 - occluder);
}

// The fraction of a light of some size that p (normal n) sees, `to_light` the unit direction
// towards its centre: the transmittance of a cone VOXGI_SHADOW_CONE_WIDENING times the light's
// width, from VOXGI_SHADOW_CONE_LIGHT_OFFSET voxels towards the light, rescaled so that the
// march's stop opacity is none, times the share of the light above the surface's plane.
float cone_visibility(GpuLight light, vec3 p, vec3 n, vec3 to_light) {
    float voxel = frame.grid_origin.w;
    float half_angle;
    float max_t;
    if (light.kind == VOXGI_LIGHT_DIRECTIONAL) {
        half_angle = 0.5 * light.size;
        max_t = 3.0e38;  // the march ends past the volume
    } else {
        float distance = length(light.position - p);
        if (!(distance > light.size)) {
            return 1.0;  // inside the sphere: it is all around
        }
        half_angle = asin(light.size / distance);
        max_t = (distance - light.size) / voxel;
    }
    float along = VOXGI_SHADOW_CONE_LIGHT_OFFSET;
    vec3 origin = to_grid(frame, p) + n * frame.cone_offset + to_light * along;
    ConeStart start = ConeStart(origin, n, frame.cone_offset + along * dot(to_light, n), true);
    float tan_half_angle = tan(half_angle) * VOXGI_SHADOW_CONE_WIDENING;
    float visible = shadow_transmittance(start, to_light, tan_half_angle, max_t - along, frame.leaf_level);
    // The part of the light below the surface's plane is hidden by the surface itself.
    float above = above_fraction(to_light, n, half_angle);
    return above * clamp((visible - (1.0 - VOXGI_CONE_OPACITY_STOP)) / VOXGI_CONE_OPACITY_STOP, 0.0, 1.0);
}
#else
layout(set = 0, binding = 7, rgba32f) uniform writeonly image2D direct_image;
#endif

const float PI = 3.14159265358979;

void main() {
    ivec2 pixel = ivec2(gl_GlobalInvocationID.xy);
    if (pixel.x >= int(frame.width) || pixel.y >= int(frame.height)) {
        return;
    }
    float depth = texelFetch(depth_texture, pixel, 0).r;
    if (!has_geometry(depth)) {
        imageStore(direct_image, pixel, vec4(0.0));
        return;
    }
    vec3 p = world_position(frame, pixel, depth);
    vec3 n = texelFetch(normal_texture, pixel, 0).xyz;
    vec3 albedo = texelFetch(base_texture, pixel, 0).rgb;
    vec3 e = vec3(0.0);
    for (uint i = 0u; i < frame.light_count; ++i) {
        vec3 to_light;
        vec3 light_e = irradiance(lights[i], p, n, to_light);
        if (any(greaterThan(light_e, vec3(0.0)))) {
#ifdef VOXGI_SOFT_SHADOWS
            if (lights[i].size > 0.0) {
                e += light_e * cone_visibility(lights[i], p, n, to_light);
                continue;
            }
#endif
            e += light_e * shadow_visibility(lights[i], p, n);
        }
    }
    imageStore(direct_image, pixel, vec4(albedo / PI * e, 1.0));
}
