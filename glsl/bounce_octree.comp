#version 450
// One more bounce of light between the voxels (src/passes/bounce.rs). One invocation per node of
// the level above the leaves, for the tile of 8 leaves it parents: its occupied leaves whose mean
// normal is defined fall into groups facing the same way (within VOXGI_BOUNCE_SHARED_NORMAL_COS
// of the group's first), and each group traces the frame's diffuse cones once, from above its
// frontmost leaf along its mean normal, through the octree's filtered radiance (the previous
// bounce's). Each leaf's radiance becomes its direct light plus its albedo x the mean incoming
// radiance (rho/pi x E), the sky included where a cone leaves the volume; its lit-side lobe gains
// its normal weighted like that light. The cones clip their kernels above the group's front
// plane, as the diffuse pass does above a pixel's, so no leaf lights itself.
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

// A tile leaf's surface as the bounce reads it; `valid` where it gathers a bounce.
struct BounceLeaf {
    bool valid;
    vec3 albedo;
    vec3 normal;  // unit, turned to the side its direct light came from
    vec4 direct;
    vec4 lobe;
};

BounceLeaf bounce_leaf(uint leaf, uint node, bool lobes) {
    BounceLeaf l;
    l.direct = push.leaf_direct.at[leaf];
    l.lobe = lobes ? push.lobe_direct.at[leaf] : vec4(0.0);
    l.albedo = unpackUnorm4x8(push.leaf_surfaces.at[2u * leaf]).rgb;
    vec3 mean_normal = unpackUnorm4x8(push.leaf_surfaces.at[2u * leaf + 1u]).xyz * 2.0 - 1.0;
    float normal_length = length(mean_normal);
    l.valid = node_occupied(node) && normal_length >= VOXGI_BOUNCE_MIN_NORMAL_LENGTH
              && any(greaterThan(l.albedo, vec3(0.0)));
    l.normal = l.valid ? mean_normal / normal_length : vec3(0.0, 0.0, 1.0);
    // The fragments' normals follow the mesh's winding; where the lights lit the leaf, the side
    // they lit (its direct lobe) is the side it faces.
    if (dot(l.lobe.xyz, l.normal) < 0.0) {
        l.normal = -l.normal;
    }
    return l;
}

// The light the diffuse cones gather from above the plane through `front` with unit normal `n`
// (radiance in the voxels' scaled units), with layout copy `copy`.
vec3 gather(vec3 front, vec3 n, uint copy) {
    ConeStart start = ConeStart(front + n * frame.cone_offset, n, frame.cone_offset, true);
    mat3 basis = tangent_frame(n);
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
    // The voxels' radiance is stored scaled (FrameConstants::radiance_scale), the sky sampled in
    // physical units.
    return gathered + sky * frame.radiance_scale;
}

void main() {
    OctreeLevel parents = state.levels[frame.leaf_level - 1u];
    OctreeLevel leaves = state.levels[frame.leaf_level];
    if (gl_GlobalInvocationID.x >= parents.node_count) {
        return;
    }
    uint parent = parents.first_node + gl_GlobalInvocationID.x;
    uint first_child = child_word(parent) & ~VOXGI_NODE_FLAG;
    if (first_child == 0u) {
        return;
    }
    uint first_leaf = first_child - leaves.first_node;
    bool lobes = cone_faces == VOXGI_LOBED_FACES;
    BounceLeaf tile[8];
    uint pending = 0u;
    for (uint octant = 0u; octant < 8u; ++octant) {
        tile[octant] = bounce_leaf(first_leaf + octant, first_child + octant, lobes);
        pending |= tile[octant].valid ? 1u << octant : 0u;
    }
    uvec3 corner = node_cell(push.node_cells, first_child);
    uint copy = 0u;
    if ((frame.cone_flags & VOXGI_FRAME_CONE_INTERLEAVED) != 0u) {
        // Neighbouring tiles take different copies of the layout, as neighbouring pixels do.
        uvec3 cell = corner >> 1u;
        copy = (cell.x + VOXGI_INTERLEAVE_EDGE * (cell.y + cell.z)) % (VOXGI_INTERLEAVE_EDGE * VOXGI_INTERLEAVE_EDGE);
    }
    vec3 bounced[8];
    for (uint octant = 0u; octant < 8u; ++octant) {
        bounced[octant] = vec3(0.0);
    }
    // At most 8 groups: each takes at least the first leaf still pending.
    for (uint group = 0u; group < 8u && pending != 0u; ++group) {
        uint first = uint(findLSB(pending));
        vec3 facing = tile[first].normal;
        uint members = 0u;
        vec3 normal_sum = vec3(0.0);
        for (uint octant = first; octant < 8u; ++octant) {
            if ((pending & (1u << octant)) != 0u && dot(tile[octant].normal, facing) >= VOXGI_BOUNCE_SHARED_NORMAL_COS) {
                members |= 1u << octant;
                normal_sum += tile[octant].normal;
            }
        }
        pending &= ~members;
        vec3 n = normalize(normal_sum);
        // The group's front plane: through the member centre farthest along its normal.
        vec3 centre_sum = vec3(0.0);
        float front = -1e30;
        for (uint octant = first; octant < 8u; ++octant) {
            if ((members & (1u << octant)) != 0u) {
                vec3 centre = vec3(corner + octant_offset(octant)) + 0.5;
                centre_sum += centre;
                front = max(front, dot(centre, n));
            }
        }
        vec3 mean_centre = centre_sum / float(bitCount(members));
        vec3 light = gather(mean_centre + n * (front - dot(mean_centre, n)), n, copy);
        for (uint octant = first; octant < 8u; ++octant) {
            if ((members & (1u << octant)) != 0u) {
                bounced[octant] = tile[octant].albedo * light;
            }
        }
    }
    for (uint octant = 0u; octant < 8u; ++octant) {
        uint leaf = first_leaf + octant;
        vec3 b = bounced[octant];
        push.leaf_radiance.at[leaf] = vec4(tile[octant].direct.rgb + b, tile[octant].direct.a);
        if (lobes) {
            vec4 lobe = tile[octant].lobe;
            lobe.xyz += tile[octant].valid ? tile[octant].normal * ((b.r + b.g + b.b) / 3.0) : vec3(0.0);
            push.leaf_lobes.at[leaf] = lobe;
        }
    }
}
