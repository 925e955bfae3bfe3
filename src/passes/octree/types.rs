//! The octree's GPU structs (twins of octree_common.glsl), its sizes per node and level, and
//! the build's binding counts.

use crate::gpu_constants::{LEAF_COUNT_LIMIT, NODE_INDEX_LEVEL, OCTREE_MAX_LEVELS};
use crate::vk::Buffer;

pub(super) const MAX_LEVELS: usize = OCTREE_MAX_LEVELS as usize;

/// Twin of `OctreeLevel` in octree_common.glsl.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct OctreeLevel {
    /// Index of the level's first node in the pool.
    pub first_node: u32,
    /// Nodes the level holds.
    pub node_count: u32,
    /// Padding to the GLSL twin's size.
    pub pad0: u32,
    /// Padding to the GLSL twin's size.
    pub pad1: u32,
}

/// Twin of `DispatchArgs`: a VkDispatchIndirectCommand padded to 16 bytes.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct DispatchArgs {
    /// Workgroups along x.
    pub x: u32,
    /// Workgroups along y.
    pub y: u32,
    /// Workgroups along z.
    pub z: u32,
    /// Padding to 16 bytes.
    pub pad: u32,
}

/// Twin of `OctreeState`: what the GPU build knows about itself.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct OctreeState {
    /// Tiles of 8 nodes requested, including any the pool could not hold.
    pub tile_count: u32,
    /// Fragments the voxelizer wrote.
    pub fragment_count: u32,
    /// Crowded slots handed out: leaves that more fragments reached than a packed count holds
    /// (see `LEAF_COUNT_LIMIT`).
    pub crowded_leaves: u32,
    /// Padding to the GLSL twin's size.
    pub pad1: u32,
    /// Dispatch size over every fragment.
    pub fragment_dispatch: DispatchArgs,
    /// One invocation per word of the crowded-fragment bitmap where the leaf write set a bit,
    /// else none.
    pub crowded_dispatch: DispatchArgs,
    /// Where each level's nodes are.
    pub levels: [OctreeLevel; MAX_LEVELS],
    /// Dispatch size over each level's nodes, written by the args pass.
    pub level_dispatch: [DispatchArgs; MAX_LEVELS],
}

impl OctreeState {
    /// Where in the state buffer the dispatch over `level`'s nodes lies, for passes that
    /// dispatch one invocation per node of a level indirectly.
    pub fn level_dispatch_offset(level: u32) -> u64 {
        (std::mem::offset_of!(OctreeState, level_dispatch) + level as usize * size_of::<DispatchArgs>()) as u64
    }
}

/// Twin of `OctreePush`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct OctreePush {
    /// The level a pass works on.
    pub level: u32,
    /// log2 of the grid resolution.
    pub leaf_level: u32,
    /// Tiles the node pool holds.
    pub tile_capacity: u32,
    /// Records the fragment list holds.
    pub fragment_capacity: u32,
    /// Leaves the accumulators hold.
    pub leaf_capacity: u32,
    /// `BRICK_*` bits: which optional brick images to fill.
    pub brick_flags: u32,
    /// `ATTRIBUTE_*` bits: which of the fragments' attributes the leaves accumulate (their
    /// sums allocated, cleared and added only then): albedo and normal when their bricks are
    /// asked for, emission when the scene emits. The count is always kept.
    pub attributes: u32,
    /// 1: the leaf resolve writes each leaf's surface after the leaves' emission in
    /// `leaf_emitted` (see [`crate::passes::octree::Octree::leaf_surface_address`]).
    pub keeps_surfaces: u32,
    /// Device address of the child words.
    pub nodes: u64,
    /// Device address of the occupancy bitmaps of the levels above the leaves.
    pub occupancy: u64,
    /// Device address of the node values.
    pub node_values: u64,
    /// Device address of the leaves' count and albedo sums.
    pub leaf_count_albedo: u64,
    /// Device address of the leaves' normal sums.
    pub leaf_normal: u64,
    /// Device address of the leaves' emission sums.
    pub leaf_emission: u64,
    /// Device address of the crowded slots (`CROWDED_LEAF_WORDS` words each).
    pub leaf_crowded: u64,
    /// Device address of the crowded-fragment bits (one per fragment of the list).
    pub crowded_fragments: u64,
    /// Device address of the tiles' parent cells (see `node_cell` in octree_nodes.glsl).
    pub node_cells: u64,
    /// Device address of the nodes' directional opacity.
    pub node_opacity: u64,
    /// Device address of the leaves' mean emission (scenes that emit) and surfaces (where kept).
    pub leaf_emitted: u64,
    /// Device address of the node index: level `node_index_level`'s node per cell, in Morton
    /// order (`INVALID_NODE` where none).
    pub node_index: u64,
}

/// The device address shaders reach an octree array at (see glsl/device_arrays.glsl); every
/// array is a [`Buffer::device_array`], which has one.
pub(super) fn address(buffer: &Buffer) -> u64 {
    buffer.device_address().unwrap_or(0)
}

/// No node (the node index's empty entry); twin of `INVALID_NODE` in octree_nodes.glsl.
pub(super) const INVALID_NODE: u32 = u32::MAX;

/// The level the node index lists, above the leaves (whose level is never initialised); twin of
/// `node_index_level` in octree_common.glsl.
pub(super) fn node_index_level(leaf_level: u32) -> u32 {
    leaf_level.saturating_sub(1).min(NODE_INDEX_LEVEL)
}

/// Words of the occupancy bitmap of `level` (2^(3 level) bits, at least one word); twin of
/// `occupancy_words` in octree_common.glsl (at most 2^22 below OCTREE_MAX_LEVELS).
pub(super) fn occupancy_words(level: u32) -> u32 {
    if level < 2 { 1 } else { 1 << (3 * level - 5) }
}

/// Bytes of a leaf's accumulator for each attribute (one 64-bit word, see `LEAF_COUNT_BITS`).
pub const LEAF_ACCUMULATOR_BYTES: u64 = 8;

/// Crowded slots for a fragment list of `fragment_capacity` (twin of `crowded_capacity` in
/// glsl/leaf_accumulator.glsl): a leaf takes one only when more
/// fragments reach it than its packed count holds, so each slot stands for more than
/// `LEAF_COUNT_LIMIT` of the fragments and they cannot run out.
pub(super) fn crowded_capacity(fragment_capacity: u32) -> u32 {
    fragment_capacity / LEAF_COUNT_LIMIT
}

/// Bytes of a node's child word.
pub(super) const CHILD_WORD_BYTES: u64 = 4;

/// Bytes of a node's values (four RGBA8 or count words): build scratch.
pub(super) const NODE_VALUE_BYTES: u64 = 16;

/// Bytes of a node's directional opacity (8 bits per axis, see glsl/opacity.glsl): build scratch.
pub(super) const NODE_OPACITY_BYTES: u64 = 4;

/// Bytes per node that tracing reads: the child word; each tile of 8 nodes adds `TILE_BYTES`
/// (see [`node_bytes`]). Values and opacity live in the bricks.
pub const NODE_BYTES: u64 = CHILD_WORD_BYTES;

/// Bytes per tile of 8 nodes: its parent's packed cell, from which its nodes' cells follow.
pub const TILE_BYTES: u64 = 4;

/// Nodes in `tiles` tiles and the root.
pub(super) fn node_capacity(tiles: u32) -> u64 {
    1 + 8 * u64::from(tiles)
}

/// Memory `node_count` nodes take (the root and whole tiles), without the leaves' emission of
/// scenes that emit.
pub fn node_bytes(node_count: u64) -> u64 {
    node_count * NODE_BYTES + node_count.saturating_sub(1) / 8 * TILE_BYTES
}

/// Storage buffers of the build's descriptor set (see octree_common.glsl); the arrays are reached
/// by address, or read through the texel set.
pub(super) const BINDINGS: u32 = 2;

/// Texel buffers of the pushed set (see `Octree::texel_descriptors`); the build pushes its
/// per-workgroup tile counts after them (`GROUP_TILES` in glsl/octree_common.glsl).
pub(super) const TEXEL_BINDINGS: usize = 8;
