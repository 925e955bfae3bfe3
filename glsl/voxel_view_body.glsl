// The voxel view (voxel_view_octree.comp, voxel_view_dense.comp): the structure the cones
// trace (with the dynamic objects' voxels), seen directly. Each pixel's primary ray walks the cells of level frame.voxel_level
// (cubes of that level's lattice spacing, 2^(leaf_level - level - 1) leaf voxels) in order
// (Amanatides & Woo) and stops at the first cell whose value at its centre, seen along the ray,
// is at least VOXGI_VOXEL_VIEW_MIN_OPACITY opaque. It shows that cell's radiance (un-premultiplied,
// exposed and tone-mapped like the final image; its opacity where the structure holds opacity
// alone), shaded by the face the ray entered through so that cells read as cubes. Rays that
// meet no such cell get NaN in the linear image and black on display.
#extension GL_GOOGLE_include_directive : require
#include "constants.glsl"
#include "frame.glsl"
#include "display.glsl"
#include "cone_push.glsl"

layout(local_size_x = VOXGI_PIXEL_GROUP_EDGE, local_size_y = VOXGI_PIXEL_GROUP_EDGE) in;

layout(set = 0, binding = 0) uniform Frame { FrameConstants frame; };
layout(set = 0, binding = 1) uniform sampler3D voxel_texture;
layout(set = 0, binding = 2, rgba32f) uniform writeonly image2D linear_image;
layout(set = 0, binding = 3, rgba8) uniform writeonly image2D display_image;
layout(set = 0, binding = 4) uniform sampler3D dynamic_texture;
// The octree's opacity bricks, where packed radiance bricks hold no opacity (cone_octree.glsl).
layout(set = 0, binding = 5) uniform sampler3D packed_opacity_texture;
#ifdef VOXGI_STRUCTURE_OCTREE
#include "cone_octree.glsl"
#else
#include "cone_dense.glsl"
#endif
#include "traced.glsl"

// Brightness of a cell face by the axis the ray crossed: x, y, z.
const vec3 FACE_SHADE = vec3(0.8, 1.0, 0.65);

void main() {
    ivec2 pixel = ivec2(gl_GlobalInvocationID.xy);
    if (pixel.x >= int(frame.width) || pixel.y >= int(frame.height)) {
        return;
    }
    // Reverse depth: 1 at the near plane, 0.5 at twice its distance.
    vec3 origin = to_grid(frame, ray_origin(frame, pixel));
    vec3 direction = normalize(to_grid(frame, world_position(frame, pixel, 0.5)) -
                               to_grid(frame, world_position(frame, pixel, 1.0)));
    uint leaf_level = frame.leaf_level;
    uint level = min(frame.voxel_level, leaf_level - 1u);
    float cell = float(1u << (leaf_level - level - 1u));
    int cells = int(1u << (level + 1u));
    float resolution = float(1u << leaf_level);

    // Where the ray enters and leaves the grid.
    vec3 safe = mix(vec3(VOXGI_TRACE_MIN_DIRECTION), direction, greaterThanEqual(abs(direction), vec3(VOXGI_TRACE_MIN_DIRECTION)));
    vec3 t_low = (vec3(0.0) - origin) / safe;
    vec3 t_high = (vec3(resolution) - origin) / safe;
    vec3 t_near = min(t_low, t_high);
    vec3 t_far = max(t_low, t_high);
    float t_enter = max(max(t_near.x, max(t_near.y, t_near.z)), 0.0);
    float t_exit = min(t_far.x, min(t_far.y, t_far.z));
    vec4 shown = vec4(0.0, 0.0, 0.0, 1.0);
    vec3 value = vec3(not_a_number());
    if (t_enter < t_exit) {
        vec3 start = (origin + direction * t_enter) / cell;
        ivec3 at = clamp(ivec3(floor(start)), ivec3(0), ivec3(cells - 1));
        ivec3 step_dir = ivec3(sign(safe));
        vec3 t_delta = abs(cell / safe);
        vec3 next_edge = (vec3(at) + max(vec3(step_dir), vec3(0.0))) * cell;
        vec3 t_next = t_enter + (next_edge - (origin + direction * t_enter)) / safe;
        int axis = t_near.x >= max(t_near.y, t_near.z) ? 0 : (t_near.y >= t_near.z ? 1 : 2);
        for (uint i = 0u; i < VOXGI_VOXEL_VIEW_MAX_STEPS; ++i) {
            vec4 s = sample_traced((vec3(at) + 0.5) * cell, level, leaf_level, direction);
            if (s.a >= VOXGI_VOXEL_VIEW_MIN_OPACITY) {
                float shade = FACE_SHADE[axis];
                if (cone_opacity_only) {
                    value = vec3(s.a);
                    shown.rgb = vec3(shade * s.a);
                } else {
                    value = s.rgb / (s.a * frame.radiance_scale);
                    shown.rgb = shade * srgb_encode(aces(value * frame.exposure));
                }
                break;
            }
            axis = t_next.x <= min(t_next.y, t_next.z) ? 0 : (t_next.y <= t_next.z ? 1 : 2);
            at[axis] += step_dir[axis];
            if (at[axis] < 0 || at[axis] >= cells) {
                break;
            }
            t_next[axis] += t_delta[axis];
        }
    }
    imageStore(linear_image, pixel, vec4(value, 1.0));
    imageStore(display_image, pixel, shown);
}
