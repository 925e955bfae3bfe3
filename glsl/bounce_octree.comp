#version 450
// One more bounce of light between the voxels (src/passes/bounce.rs): every occupied leaf whose
// mean normal is defined traces the frame's diffuse cones from its centre, along that normal,
// through the octree's filtered radiance (the previous bounce's), and its radiance becomes its
// direct light plus albedo x the mean incoming radiance (rho/pi x E), the sky included where a
// cone leaves the volume. Its lit-side lobe gains the normal weighted like that light. The cones
// clip their kernels above the leaf, as the diffuse pass does, so no leaf lights itself.
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_shader_explicit_arithmetic_types_int64 : require
#define VOXGI_INT64
#include "constants.glsl"
#include "frame.glsl"
#include "tangent_frame.glsl"
#include "octree_types.glsl"

layout(local_size_x = VOXGI_OCTREE_LOCAL_SIZE) in;

struct GpuCone {
    vec4 direction;  // xyz: unit direction in the normal's frame (z along the normal); w: tan(half-angle)
    vec4 weight;     // x: the region's projected solid angle / pi
};

#define VOXGI_CONE_SPECIALIZED
#define VOXGI_BOUNCE_PUSH
#include "cone_push.glsl"

layout(set = 0, binding = 0) uniform Frame { FrameConstants frame; };
layout(set = 0, binding = 1) readonly buffer Cones { GpuCone cones[]; };
layout(set = 0, binding = 2) uniform State { OctreeState state; };
layout(set = 0, binding = 3) uniform sampler3D voxel_texture;
layout(set = 0, binding = 4) uniform sampler3D dynamic_texture;
layout(set = 0, binding = 5) uniform sampler3D packed_opacity_texture;
#include "cone_octree.glsl"
#include "cone.glsl"
layout(set = 0, binding = 7) uniform sampler2D sky_texture;
#include "sky.glsl"

void main() {
    OctreeLevel leaves = state.levels[frame.leaf_level];
    uint leaf = gl_GlobalInvocationID.x;
    if (leaf >= leaves.node_count) {
        return;
    }
    uint node = leaves.first_node + leaf;
    vec4 direct = push.leaf_direct.at[leaf];
    bool lobes = cone_faces == VOXGI_LOBED_FACES;
    vec4 lobe = lobes ? push.lobe_direct.at[leaf] : vec4(0.0);
    vec3 bounced = vec3(0.0);
    vec3 albedo = unpackUnorm4x8(push.leaf_surfaces.at[2u * leaf]).rgb;
    vec3 mean_normal = unpackUnorm4x8(push.leaf_surfaces.at[2u * leaf + 1u]).xyz * 2.0 - 1.0;
    float normal_length = length(mean_normal);
    if (node_occupied(node) && normal_length >= VOXGI_BOUNCE_MIN_NORMAL_LENGTH && any(greaterThan(albedo, vec3(0.0)))) {
        // The fragments' normals follow the mesh's winding; where the lights lit the leaf, the
        // side they lit (its direct lobe) is the side it faces.
        vec3 n = mean_normal / normal_length;
        if (dot(lobe.xyz, n) < 0.0) {
            n = -n;
        }
        vec3 centre = vec3(node_cell(push.node_cells, node)) + 0.5;
        ConeStart start = ConeStart(centre + n * frame.cone_offset, n, frame.cone_offset, true);
        mat3 basis = tangent_frame(n);
        uint copy = 0u;
        if ((frame.cone_flags & VOXGI_FRAME_CONE_INTERLEAVED) != 0u) {
            // Neighbouring leaves take different copies of the layout, as neighbouring pixels do.
            uvec3 cell = node_cell(push.node_cells, node);
            copy = (cell.x + VOXGI_INTERLEAVE_EDGE * (cell.y + cell.z)) % (VOXGI_INTERLEAVE_EDGE * VOXGI_INTERLEAVE_EDGE);
        }
        vec3 gathered = vec3(0.0);
        vec3 sky = vec3(0.0);
        for (uint k = 0u; k < frame.cone_count && k < VOXGI_MAX_CONES; ++k) {
            GpuCone cone = cones[copy * frame.cone_count + k];
            vec3 direction = basis * cone.direction.xyz;
            ConeResult r = march_cone(start, direction, cone.direction.w, frame.max_distance, 0.0,
                                      frame.step_fraction, frame.leaf_level);
            gathered += cone.weight.x * r.radiance;
            if (cone_sky && r.escaped > 0.0) {
                sky += cone.weight.x * r.escaped * sky_radiance(direction, cone.direction.w);
            }
        }
        // The voxels' radiance is stored scaled (FrameConstants::radiance_scale), the sky sampled
        // in physical units.
        bounced = albedo * (gathered + sky * frame.radiance_scale);
        lobe.xyz += n * ((bounced.r + bounced.g + bounced.b) / 3.0);
    }
    push.leaf_radiance.at[leaf] = vec4(direct.rgb + bounced, direct.a);
    if (lobes) {
        push.leaf_lobes.at[leaf] = lobe;
    }
}
