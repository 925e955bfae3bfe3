#version 450
// The diffuse filter: with interleaved cones each pixel of a tile traced its own copy of the
// cone layout, and this averages them back together over a window one pixel wider than the
// tile, its end rows and columns at half weight, so that every copy weighs the same. A
// neighbour counts only where it shows the same surface: weighted down by how far it lies off
// this pixel's tangent plane (to zero at VOXGI_FILTER_PLANE_TOLERANCE voxels) and by how far
// its normal turns (the cosine to the power VOXGI_FILTER_NORMAL_POWER), so light does not
// bleed across silhouettes and creases. Pixels without geometry pass through. It averages light
// before the albedo multiplies it (in the composite), so textures keep their detail.
#extension GL_GOOGLE_include_directive : require
#include "constants.glsl"
#include "frame.glsl"

layout(local_size_x = VOXGI_PIXEL_GROUP_EDGE, local_size_y = VOXGI_PIXEL_GROUP_EDGE) in;

layout(set = 0, binding = 0) uniform Frame { FrameConstants frame; };
layout(set = 0, binding = 1) uniform sampler2D depth_texture;
layout(set = 0, binding = 2) uniform sampler2D normal_texture;
layout(set = 0, binding = 3, rgba32f) uniform readonly image2D interleaved_image;  // rgb incoming light, a AO
layout(set = 0, binding = 4, rgba32f) uniform writeonly image2D diffuse_image;

const int REACH = int(VOXGI_INTERLEAVE_EDGE) / 2;

// The window's weight along one axis at offset `o` from the centre.
float window(int o) {
    return abs(o) == REACH ? 0.5 : 1.0;
}

void main() {
    ivec2 pixel = ivec2(gl_GlobalInvocationID.xy);
    ivec2 size = ivec2(frame.width, frame.height);
    if (pixel.x >= size.x || pixel.y >= size.y) {
        return;
    }
    float depth = texelFetch(depth_texture, pixel, 0).r;
    if (!has_geometry(depth)) {
        imageStore(diffuse_image, pixel, imageLoad(interleaved_image, pixel));
        return;
    }
    vec3 p = world_position(frame, pixel, depth);
    vec3 n = texelFetch(normal_texture, pixel, 0).xyz;
    float tolerance = VOXGI_FILTER_PLANE_TOLERANCE * frame.grid_origin.w;
    vec4 sum = vec4(0.0);
    float total = 0.0;
    for (int dy = -REACH; dy <= REACH; ++dy) {
        for (int dx = -REACH; dx <= REACH; ++dx) {
            ivec2 q = pixel + ivec2(dx, dy);
            if (any(lessThan(q, ivec2(0))) || any(greaterThanEqual(q, size))) {
                continue;
            }
            float q_depth = texelFetch(depth_texture, q, 0).r;
            if (!has_geometry(q_depth)) {
                continue;
            }
            float off_plane = abs(dot(world_position(frame, q, q_depth) - p, n));
            float turn = max(dot(texelFetch(normal_texture, q, 0).xyz, n), 0.0);
            float weight = window(dx) * window(dy) * max(1.0 - off_plane / tolerance, 0.0)
                           * pow(turn, VOXGI_FILTER_NORMAL_POWER);
            sum += weight * imageLoad(interleaved_image, q);
            total += weight;
        }
    }
    // The centre always counts (weight 1), so total > 0.
    imageStore(diffuse_image, pixel, sum / total);
}
