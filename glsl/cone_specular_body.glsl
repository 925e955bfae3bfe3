// Specular reflection by one cone along the reflected view direction (cone_specular_octree.comp,
// cone_specular_dense.comp). Aperture from roughness: half-angle = alpha * 90 degrees with the
// GGX width alpha = roughness^2, clamped to [VOXGI_MIN_CONE_HALF_ANGLE, VOXGI_MAX_CONE_HALF_ANGLE];
// lobes wider than VOXGI_WIDE_LOBE_START blend to the diffuse cones' mean incoming radiance times
// the share of the lobe above the surface;
// the gathered radiance (with the sky seen through what the cone leaves the volume with, where one
// is set) is weighted by Schlick's Fresnel term with
// F0 = mix(0.04, base colour, metallic).
#extension GL_GOOGLE_include_directive : require
#include "constants.glsl"
#include "frame.glsl"

layout(local_size_x = VOXGI_PIXEL_GROUP_EDGE, local_size_y = VOXGI_PIXEL_GROUP_EDGE) in;

#define VOXGI_CONE_SPECIALIZED
#include "cone_push.glsl"

layout(set = 0, binding = 0) uniform Frame { FrameConstants frame; };
layout(set = 0, binding = 1) uniform sampler2D depth_texture;
layout(set = 0, binding = 2) uniform sampler2D normal_texture;
layout(set = 0, binding = 3) uniform sampler2D base_texture;
layout(set = 0, binding = 4) uniform sampler2D material_texture;
layout(set = 0, binding = 5) uniform sampler3D voxel_texture;
layout(set = 0, binding = 6, rgba32f) uniform writeonly image2D specular_image;
layout(set = 0, binding = 7) uniform sampler3D dynamic_texture;
// The octree's opacity bricks, where packed radiance bricks hold no opacity (cone_octree.glsl).
layout(set = 0, binding = 8) uniform sampler3D packed_opacity_texture;
#ifdef VOXGI_STRUCTURE_OCTREE
#include "cone_octree.glsl"
#else
// The dense grid's occupancy, which the cone marches probe (cone_dense.glsl, cone.glsl).
#define VOXGI_CONE_OCCUPANCY_BINDING 9
#include "cone_dense.glsl"
#endif
#include "cone.glsl"
layout(set = 0, binding = 10) uniform sampler2D sky_texture;
#include "sky.glsl"
#include "cone_above.glsl"
// The diffuse cones' mean incoming radiance (rgb) at each pixel (cone_diffuse_body.glsl, filtered),
// which a lobe wider than those cones takes instead of its own cone.
layout(set = 0, binding = 11, rgba32f) uniform readonly image2D incoming_image;

const float HALF_PI = 1.57079632679490;
const float PI = 3.14159265358979;

void main() {
    ivec2 pixel = ivec2(gl_GlobalInvocationID.xy);
    if (pixel.x >= int(frame.width) || pixel.y >= int(frame.height)) {
        return;
    }
    float depth = texelFetch(depth_texture, pixel, 0).r;
    if (!has_geometry(depth)) {
        imageStore(specular_image, pixel, vec4(0.0));
        return;
    }
    vec3 world = world_position(frame, pixel, depth);
    vec3 n = texelFetch(normal_texture, pixel, 0).xyz;
    vec3 to_eye = ray_origin(frame, pixel) - world;
    vec3 v = dot(to_eye, to_eye) > 0.0 ? normalize(to_eye) : n;
    vec3 direction = reflect(-v, n);
    vec2 metallic_roughness = texelFetch(material_texture, pixel, 0).rg;
    float alpha = metallic_roughness.y * metallic_roughness.y;
    float half_angle = clamp(alpha * HALF_PI, VOXGI_MIN_CONE_HALF_ANGLE, VOXGI_MAX_CONE_HALF_ANGLE);
    ConeStart start = cone_start(frame, world, n, frame.specular_offset);
    float tan_half_angle = tan(half_angle);
    // A wide lobe takes the diffuse cones' light (see VOXGI_WIDE_LOBE_START), the full width none
    // of its own cone's.
    float wide = smoothstep(VOXGI_WIDE_LOBE_START, VOXGI_WIDE_LOBE_FULL, half_angle);
    vec3 seen = vec3(0.0);
    if (wide < 1.0) {
        ConeResult r = march_cone(start, direction, tan_half_angle, frame.max_distance, 0.0, frame.step_fraction,
                                  frame.leaf_level);
        seen = r.radiance / frame.radiance_scale;
        if (cone_sky && r.escaped > 0.0) {
            seen += r.escaped * sky_radiance(direction, tan_half_angle);
        }
    }
    if (wide > 0.0) {
        vec3 gathered = imageLoad(incoming_image, pixel).rgb * above_fraction(direction, n, half_angle);
        seen = mix(seen, gathered, wide);
    }
    vec3 base = texelFetch(base_texture, pixel, 0).rgb;
    vec3 f0 = mix(vec3(0.04), base, metallic_roughness.x);
    float cosine = clamp(dot(n, v), 0.0, 1.0);
    vec3 fresnel = f0 + (1.0 - f0) * pow(1.0 - cosine, 5.0);
    imageStore(specular_image, pixel, vec4(fresnel * seen, 1.0));
}
