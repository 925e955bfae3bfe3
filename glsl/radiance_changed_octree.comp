#version 450
// Lists the nodes of level `push.level` whose values an update over the changed leaves
// recomputes (RADIANCE_CHANGED_ONLY): those whose cell, widened by one cell of the level, meets
// the box of changed leaves — a node's value filters its children, and its brick's samples the
// cells of the level below within half a cell of it. The radiance passes then dispatch over the
// list alone (see level_node), the other nodes keeping what the last update gave them.
#extension GL_GOOGLE_include_directive : require
#extension GL_KHR_shader_subgroup_ballot : require
#include "radiance_octree.glsl"

void main() {
    uint node = level_node(push.level);
    bool listed = node != INVALID_NODE && meets_changed_box(node_cell(push.node_cells, node), push.level, 1u);
    // One reservation per subgroup: every listed node would contend for the level's count.
    uvec4 ballot = subgroupBallot(listed);
    uint listed_count = subgroupBallotBitCount(ballot);
    if (listed_count == 0u) {
        return;
    }
    uint args = VOXGI_CHANGED_LEVEL_ARGS_WORD + 4u * push.level;
    uint first = 0u;
    if (subgroupElect()) {
        first = atomicAdd(push.changed_box.at[args + 3u], listed_count);
        uint end = first + listed_count;
        atomicMax(push.changed_box.at[args], (end + VOXGI_OCTREE_LOCAL_SIZE - 1u) / VOXGI_OCTREE_LOCAL_SIZE);
    }
    first = subgroupBroadcastFirst(first);
    if (listed) {
        uint at = first + subgroupBallotExclusiveBitCount(ballot);
        push.changed_box.at[VOXGI_CHANGED_NODES_WORD + state.levels[push.level].first_node + at] = node;
    }
}
