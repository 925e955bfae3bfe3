// Ambient occlusion and indirect diffuse light by cone tracing (cone_diffuse_octree.comp,
// cone_diffuse_dense.comp): K cones over the hemisphere of each G-buffer pixel's normal, laid
// out on the host so that cone k stands for a region of the hemisphere whose projected solid
// angle is pi * weight_k (the weights sum to 1: the cosine integral is exact for the layout).
// AO = sum_k weight_k (1 - opacity of cone k within ao_radius) (with FRAME_CONE_AO_FALLOFF each
// occluder weighted by 1 - distance / ao_radius); the indirect outgoing radiance
// is rho/pi * E with E = pi * sum_k weight_k L_k, i.e. rho * sum_k weight_k L_k, L_k with the sky
// seen through the transmittance cone k leaves the volume with (sky.glsl), where one is set: this
// pass writes the mean incoming radiance sum_k weight_k L_k and the composite multiplies it by
// rho. With
// interleaved cones each pixel of a VOXGI_INTERLEAVE_EDGE^2 tile traces its own copy of the
// layout, which the diffuse filter (diffuse_filter.comp) averages back together.
#extension GL_GOOGLE_include_directive : require
#include "constants.glsl"
#include "frame.glsl"
#include "tangent_frame.glsl"

layout(local_size_x = VOXGI_PIXEL_GROUP_EDGE, local_size_y = VOXGI_PIXEL_GROUP_EDGE) in;

struct GpuCone {
    vec4 direction;  // xyz: unit direction in the normal's frame (z along the normal); w: tan(half-angle)
    vec4 weight;     // x: the region's projected solid angle / pi
};

#define VOXGI_CONE_SPECIALIZED
#include "cone_push.glsl"

layout(set = 0, binding = 0) uniform Frame { FrameConstants frame; };
// Interleaved: VOXGI_INTERLEAVE_EDGE^2 copies of the layout, copy l's cone k at l * cone_count + k.
layout(set = 0, binding = 1) readonly buffer Cones { GpuCone cones[]; };
layout(set = 0, binding = 2) uniform sampler2D depth_texture;
layout(set = 0, binding = 3) uniform sampler2D normal_texture;
layout(set = 0, binding = 4) uniform sampler3D voxel_texture;
// rgb: the mean incoming radiance sum_k weight_k L_k (the composite multiplies by the albedo); a: AO.
layout(set = 0, binding = 5, rgba32f) uniform writeonly image2D diffuse_image;
layout(set = 0, binding = 6) uniform sampler3D dynamic_texture;
// The octree's opacity bricks, where packed radiance bricks hold no opacity (cone_octree.glsl).
layout(set = 0, binding = 7) uniform sampler3D packed_opacity_texture;
#ifdef VOXGI_STRUCTURE_OCTREE
#include "cone_octree.glsl"
#else
// The dense grid's occupancy, which the cone marches probe (cone_dense.glsl, cone.glsl).
#define VOXGI_CONE_OCCUPANCY_BINDING 8
#include "cone_dense.glsl"
#endif
#include "cone.glsl"
layout(set = 0, binding = 9) uniform sampler2D sky_texture;
#include "sky.glsl"

void main() {
    ivec2 pixel = ivec2(gl_GlobalInvocationID.xy);
    if (pixel.x >= int(frame.width) || pixel.y >= int(frame.height)) {
        return;
    }
    float depth = texelFetch(depth_texture, pixel, 0).r;
    if (!has_geometry(depth)) {
        imageStore(diffuse_image, pixel, vec4(0.0, 0.0, 0.0, 1.0));
        return;
    }
    vec3 n = texelFetch(normal_texture, pixel, 0).xyz;
    ConeStart start = cone_start(frame, world_position(frame, pixel, depth), n, frame.cone_offset);
    start.clip_kernels = (frame.cone_flags & VOXGI_FRAME_CONE_CLIP_KERNELS) != 0u;
    mat3 basis = tangent_frame(n);
    uint copy = 0u;
    if ((frame.cone_flags & VOXGI_FRAME_CONE_INTERLEAVED) != 0u) {
        uvec2 place = uvec2(pixel) % VOXGI_INTERLEAVE_EDGE;
        copy = place.x + VOXGI_INTERLEAVE_EDGE * place.y;
    }
    bool radiance = cone_gather_radiance;
    bool ao_falloff = (frame.cone_flags & VOXGI_FRAME_CONE_AO_FALLOFF) != 0u;
    float max_t = radiance ? frame.max_distance : min(frame.max_distance, frame.ao_radius);
    float ao = 0.0;
    vec3 gathered = vec3(0.0);
    vec3 sky = vec3(0.0);
    for (uint k = 0u; k < frame.cone_count && k < VOXGI_MAX_CONES; ++k) {
        GpuCone cone = cones[copy * frame.cone_count + k];
        vec3 direction = basis * cone.direction.xyz;
        ConeResult r = march_cone(start, direction, cone.direction.w, max_t, frame.ao_radius, frame.step_fraction,
                                  frame.leaf_level);
        ao += cone.weight.x * (1.0 - (ao_falloff ? r.near_weighted : r.near_opacity));
        gathered += cone.weight.x * r.radiance;
        if (cone_sky && r.escaped > 0.0) {
            sky += cone.weight.x * r.escaped * sky_radiance(direction, cone.direction.w);
        }
    }
    // Voxel radiance is stored scaled (FrameConstants::radiance_scale): back to physical units;
    // the sky is sampled in them. The albedo is left to the composite, so the diffuse filter
    // averages light, not texture, and the specular cone of a rough surface can reuse it.
    vec3 incoming = gathered / frame.radiance_scale + sky;
    imageStore(diffuse_image, pixel, vec4(radiance ? incoming : vec3(0.0), ao));
}
