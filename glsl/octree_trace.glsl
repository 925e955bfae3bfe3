// Ray casting through the sparse voxel octree, for any pass that includes it. The includer
// declares a push block `push` holding the child words as `UintArray nodes` (see
// device_arrays.glsl) and includes octree_nodes.glsl.
//
// The ray is in grid units: the octree spans [0, resolution]^3. Traversal keeps the current cell
// as integer coordinates on its level and the node path in a fixed stack, so it never
// accumulates positional error: entering a cell descends into the child the ray is in at its
// entry distance; leaving a cell flips that axis's index bit to the sibling, or pops to the
// parent when the bit shows the step leaves it, and steps there. Exit ties (edges, corners) are
// broken as in the CPU reference DDA (see exit_axis).

struct TraceResult {
    bool hit;
    float t;          // distance along the ray where the hit cell is entered
    uint node;
    uint level;
    uvec3 cell;       // cell coordinates on `level`
    uint steps;
    bool exhausted;   // stopped at VOXGI_TRACE_STEP_LIMIT
};

// Distance to the far face of `cell` (of edge `size`) along each axis; "never" for axes the ray
// does not move along.
vec3 cell_exit(vec3 origin, vec3 inv_direction, bvec3 moving, bvec3 positive, uvec3 cell, float size) {
    vec3 far_face = (vec3(cell) + vec3(positive)) * size;
    vec3 t = (far_face - origin) * inv_direction;
    return mix(vec3(3.0e38), t, moving);
}

// The axis to step: the nearest exit; at an edge or corner (exits tied) the axis whose crossed
// plane is the coarsest boundary (most trailing zeros in leaf units), then the lowest axis. The
// reference DDA breaks ties the same way, which makes the cells a hierarchical walk visits at a
// corner the same as a flat one's: a coarse step never skips a cell the fine walk enters.
uint exit_axis(vec3 exits, bvec3 moving, bvec3 positive, uvec3 cell, uint shift) {
    float nearest = min(exits.x, min(exits.y, exits.z));
    uint axis = 0u;
    int coarsest = -1;
    for (uint a = 0u; a < 3u; ++a) {
        if (!moving[a] || exits[a] != nearest) {
            continue;
        }
        uint plane = (cell[a] + (positive[a] ? 1u : 0u)) << shift;
        int zeros = plane == 0u ? 32 : findLSB(plane);
        if (zeros > coarsest) {
            axis = a;
            coarsest = zeros;
        }
    }
    return axis;
}

TraceResult trace_octree(vec3 origin, vec3 direction, uint target_level, uint leaf_level, float max_t) {
    TraceResult result = TraceResult(false, 0.0, 0u, 0u, uvec3(0u), 0u, false);
    float resolution = float(1u << leaf_level);
    // Signs come from the bit pattern so that -0.0 counts as negative, like the reference.
    bvec3 positive = bvec3(!(direction.x < 0.0 || (direction.x == 0.0 && floatBitsToUint(direction.x) != 0u)),
                           !(direction.y < 0.0 || (direction.y == 0.0 && floatBitsToUint(direction.y) != 0u)),
                           !(direction.z < 0.0 || (direction.z == 0.0 && floatBitsToUint(direction.z) != 0u)));
    bvec3 moving = greaterThanEqual(abs(direction), vec3(VOXGI_TRACE_MIN_DIRECTION));
    vec3 safe = mix(mix(vec3(-VOXGI_TRACE_MIN_DIRECTION), vec3(VOXGI_TRACE_MIN_DIRECTION), positive), direction, moving);
    vec3 inv_direction = 1.0 / safe;

    // Slab test against the root cube; a ray parallel to an axis must start inside its slab.
    vec3 t_low = (vec3(0.0) - origin) * inv_direction;
    vec3 t_high = (vec3(resolution) - origin) * inv_direction;
    vec3 t_near = mix(vec3(-3.0e38), min(t_low, t_high), moving);
    vec3 t_far = mix(vec3(3.0e38), max(t_low, t_high), moving);
    bvec3 inside_slab = bvec3(origin.x >= 0.0 && origin.x <= resolution, origin.y >= 0.0 && origin.y <= resolution,
                              origin.z >= 0.0 && origin.z <= resolution);
    if ((!moving.x && !inside_slab.x) || (!moving.y && !inside_slab.y) || (!moving.z && !inside_slab.z)) {
        return result;
    }
    float t = max(max(max(t_near.x, t_near.y), t_near.z), 0.0);
    float t_exit = min(min(t_far.x, t_far.y), t_far.z);
    if (t > t_exit || t > max_t) {
        return result;
    }

    bool stepped = false;
    uint stack[VOXGI_OCTREE_MAX_LEVELS];
    uint level = 0u;
    uvec3 cell = uvec3(0u);
    stack[0] = 0u;
    target_level = min(target_level, leaf_level);
    for (uint step = 0u; step < VOXGI_TRACE_STEP_LIMIT; ++step) {
        result.steps = step + 1u;
        uint node = stack[level];
        float size = resolution / float(1u << level);
        if (node_occupied(node)) {
            if (level == target_level) {
                result.hit = true;
                result.t = t;
                result.node = node;
                result.level = level;
                result.cell = cell;
                return result;
            }
            // Enter the child the ray is in at distance t. On a child boundary the choice follows
            // the reference DDA: where the ray starts, the side it moves into; after a step, the
            // side it comes from on the axes it has not stepped yet (at an edge or corner the
            // DDA steps one axis at a time, lowest first).
            vec3 p = origin + direction * t;
            vec3 middle = (vec3(cell) + 0.5) * size;
            bvec3 moving_into = bvec3(mix(vec3(greaterThan(p, middle)), vec3(greaterThanEqual(p, middle)), positive));
            bvec3 coming_from = bvec3(mix(vec3(greaterThanEqual(p, middle)), vec3(greaterThan(p, middle)), positive));
            bvec3 use_from = bvec3(stepped && moving.x, stepped && moving.y, stepped && moving.z);
            uvec3 upper = uvec3(mix(vec3(moving_into), vec3(coming_from), use_from));
            upper = min(upper, uvec3(1u));
            cell = cell * 2u + upper;
            uint first_child = push.nodes.at[node] & ~VOXGI_NODE_FLAG;
            level += 1u;
            stack[level] = first_child + (upper.x | (upper.y << 1u) | (upper.z << 2u));
            continue;
        }
        // Empty: leave through the nearest far face.
        vec3 exits = cell_exit(origin, inv_direction, moving, positive, cell, size);
        uint axis = exit_axis(exits, moving, positive, cell, leaf_level - level);
        t = max(t, exits[axis]);
        if (t > max_t || exits[axis] >= 3.0e38) {
            return result;
        }
        stepped = true;
        // Flip the index bit towards the step, popping while the step leaves the parent.
        while (true) {
            if (level == 0u) {
                return result;  // left the root
            }
            uint bit = cell[axis] & 1u;
            bool forward = positive[axis];
            if ((forward && bit == 0u) || (!forward && bit == 1u)) {
                cell[axis] = forward ? cell[axis] + 1u : cell[axis] - 1u;
                uint first_sibling = push.nodes.at[stack[level - 1u]] & ~VOXGI_NODE_FLAG;
                uvec3 octant = cell & 1u;
                stack[level] = first_sibling + (octant.x | (octant.y << 1u) | (octant.z << 2u));
                break;
            }
            level -= 1u;
            cell >>= 1u;
        }
    }
    result.exhausted = true;
    return result;
}
