#version 450
// The temporal filter: each pixel's AO and indirect light are blended with the history, what
// the last frame recorded with these targets showed at the same surface point. The point is
// projected into the history's view, and the four history pixels around it count (bilinearly)
// where their stored surface lies on this pixel's tangent plane, within
// VOXGI_TEMPORAL_PLANE_TOLERANCE voxels: a surface uncovered since (a disocclusion, a
// silhouette) finds none and takes this frame's value alone. The history is clamped, channel
// by channel, into the range of this frame's values over the pixel's 3x3 neighbours that see
// a surface, so a light that changes, or an object that moves off a surface, leaves no ghost:
// a history the new neighbourhood cannot hold is brought to its edge. With a still camera the
// pixel's own history is taken without resampling, and the blend, history + blend * (new -
// history), is exact where the two agree, so a still frame repeated stays the same to the bit.
// Writes the filtered value into the next history, with the surface (the pass then copies it
// over the frame's: neighbours are read from the frame's image, so it is not written here).
#extension GL_GOOGLE_include_directive : require
#include "constants.glsl"
#include "frame.glsl"

layout(local_size_x = VOXGI_PIXEL_GROUP_EDGE, local_size_y = VOXGI_PIXEL_GROUP_EDGE) in;

layout(push_constant) uniform TemporalPush {
    mat4 history_view_proj;  // world -> clip of the frame the history holds
    float blend;             // the new frame's weight
    uint flags;              // VOXGI_TEMPORAL_* bits
    uint pad0;
    uint pad1;
} push;

layout(set = 0, binding = 0) uniform Frame { FrameConstants frame; };
layout(set = 0, binding = 1) uniform sampler2D depth_texture;
layout(set = 0, binding = 2) uniform sampler2D normal_texture;
layout(set = 0, binding = 3, rgba32f) uniform readonly image2D diffuse_image;  // rgb indirect light, a AO
layout(set = 0, binding = 4, rgba32f) uniform readonly image2D history_diffuse;
layout(set = 0, binding = 5, rgba32f) uniform readonly image2D history_surface;  // xyz world position, w 1 where seen
layout(set = 0, binding = 6, rgba32f) uniform writeonly image2D next_diffuse;
layout(set = 0, binding = 7, rgba32f) uniform writeonly image2D next_surface;

void main() {
    ivec2 pixel = ivec2(gl_GlobalInvocationID.xy);
    ivec2 size = ivec2(frame.width, frame.height);
    if (pixel.x >= size.x || pixel.y >= size.y) {
        return;
    }
    vec4 current = imageLoad(diffuse_image, pixel);
    float depth = texelFetch(depth_texture, pixel, 0).r;
    if (!has_geometry(depth)) {
        imageStore(next_diffuse, pixel, current);
        imageStore(next_surface, pixel, vec4(0.0));
        return;
    }
    vec3 p = world_position(frame, pixel, depth);
    vec3 n = texelFetch(normal_texture, pixel, 0).xyz;
    float tolerance = VOXGI_TEMPORAL_PLANE_TOLERANCE * frame.grid_origin.w;
    vec4 history = vec4(0.0);
    float weight = 0.0;
    if ((push.flags & VOXGI_TEMPORAL_HISTORY) != 0u) {
        // Where the point lay in the history's image, in pixels from its first pixel's centre.
        vec2 at;
        if ((push.flags & VOXGI_TEMPORAL_STILL) != 0u) {
            at = vec2(pixel);
        } else {
            vec4 clip = push.history_view_proj * vec4(p, 1.0);
            at = clip.w > 0.0 ? (clip.xy / clip.w * 0.5 + 0.5) * vec2(size) - 0.5 : vec2(-2.0);
        }
        ivec2 first = ivec2(floor(at));
        vec2 f = at - vec2(first);
        for (int corner = 0; corner < 4; ++corner) {
            ivec2 offset = ivec2(corner & 1, corner >> 1);
            ivec2 q = first + offset;
            float bilinear = (offset.x == 1 ? f.x : 1.0 - f.x) * (offset.y == 1 ? f.y : 1.0 - f.y);
            if (bilinear <= 0.0 || any(lessThan(q, ivec2(0))) || any(greaterThanEqual(q, size))) {
                continue;
            }
            vec4 surface = imageLoad(history_surface, q);
            if (surface.w == 0.0 || abs(dot(surface.xyz - p, n)) > tolerance) {
                continue;
            }
            history += bilinear * imageLoad(history_diffuse, q);
            weight += bilinear;
        }
    }
    // A history found with at least this much of its bilinear weight is trusted.
    vec4 filtered = current;
    if (weight > VOXGI_TEMPORAL_MIN_WEIGHT) {
        vec4 low = current;
        vec4 high = current;
        for (int neighbour = 0; neighbour < 9; ++neighbour) {
            ivec2 q = pixel + ivec2(neighbour % 3 - 1, neighbour / 3 - 1);
            if (any(lessThan(q, ivec2(0))) || any(greaterThanEqual(q, size)) ||
                !has_geometry(texelFetch(depth_texture, q, 0).r)) {
                continue;
            }
            vec4 value = imageLoad(diffuse_image, q);
            low = min(low, value);
            high = max(high, value);
        }
        history = clamp(history / weight, low, high);
        filtered = history + push.blend * (current - history);
    }
    imageStore(next_diffuse, pixel, filtered);
    imageStore(next_surface, pixel, vec4(p, 1.0));
}
