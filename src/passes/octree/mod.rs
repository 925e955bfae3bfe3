//! The sparse voxel octree, built top-down on the GPU from the voxelizer's fragment list
//! ([`crate::passes::voxelize`]) with no readback between levels; `glsl/octree_*.comp`.
//!
//! # Layout
//!
//! Node 0 is the root; every other node sits in a tile of 8 siblings. An interior node's word is
//! the index of its first child (0: none), a leaf's `LEAF_OCCUPIED` where it holds a fragment (0
//! for an empty sibling). The build subdivides exactly the occupied cells, so a nonzero word
//! means occupied at every level and tracing needs no other per-node data. Levels are contiguous
//! in the node pool, so a level is a range. What tracing, injection and the radiance filter read
//! is 4.5 bytes a node: the child word, and per tile its parent's packed cell (from which
//! `node_cell` derives each node's; passes use cells to find neighbours), plus each leaf's mean
//! emission (4 bytes) for scenes that emit. The node values (RGBA8 albedo, normal and emission and
//! the occupied-leaf count, 16 bytes), the directional opacity (8 bits per axis), the leaf
//! accumulators and the occupancy bitmaps are build scratch: the brick fill
//! ([`crate::passes::bricks`]) turns them into bricks, and [`Octree::release_scratch`] gives them
//! back unless the caller keeps them to build again.
//!
//! # The build: one command buffer
//!
//! 1. `begin` clears the build state from the fragment count and writes the first indirect
//!    arguments.
//! 2. `occupancy`: the one pass over the fragments before the leaves sets each fragment's cell
//!    bit one level above the leaves in a Morton-order bitmap (a cell's 8 children are one byte
//!    of the finer level's bitmap); `Lk: occupancy` reduces it to every coarser level.
//! 3. Per level: `flag` (one invocation per node: mark it when its cell's bit is set, so
//!    O(nodes) per level, not O(fragments); each workgroup counts what it marked), `tile
//!    offsets` (one workgroup: a prefix sum of those counts gives each workgroup its first
//!    tile), `allocate` (a flagged node takes its workgroup's first tile plus the marked nodes
//!    before it there), `args` (one invocation: the next level's node range and dispatch size)
//!    and `init` (clears the new level). Every dispatch but `begin`, `tile offsets` and `args` is
//!    `vkCmdDispatchIndirect` on arguments written on the GPU.
//!
//!    Tiles follow the nodes' order, not the order in which workgroups reach an atomic counter:
//!    the root's children lie in octant order, so every level lies in Morton order of its cells
//!    and the same scene builds the same node array, bit for bit, on any run. That matters past
//!    the nodes: bricks sit in the pool by node index, and a brick elsewhere in the pool is
//!    sampled with other rounding, so an allocation in arrival order makes two runs' frames
//!    differ in their last bits.
//! 4. `leaf write`, per fragment: one load from the node index (the nodes of level
//!    `NODE_INDEX_LEVEL` by cell in Morton order) and a walk of the levels below to its leaf. Each
//!    accumulator is one 64-bit word per leaf (`glsl/leaf_accumulator.glsl`): a 10-bit count (in
//!    the count-and-albedo word) and three 18-bit channel sums, so one compare-and-swap claims
//!    the count with the albedo and one add each brings the normal and the emission. No field
//!    carries into its neighbour, since the packed count stops at `LEAF_COUNT_LIMIT` = 1,022 and
//!    1,022 · 255 < 2¹⁸. Albedo and normal sums are kept only when their bricks are asked for
//!    ([`crate::gi::VoxelSettings::attribute_bricks`], `normals`), emission only when the scene
//!    emits: the GI frame's leaves keep the count alone for most scenes.
//! 5. `crowded leaves`: a fragment that finds its leaf's packed count full sets its bit in a
//!    bitmap and raises this pass's dispatch (none without such a bit). The first such fragment
//!    of a leaf locks its word, takes a crowded slot with 32-bit fields (counting to 2²⁴ − 1),
//!    moves the sums there and writes the slot's index into the word; every marked fragment then
//!    adds in the slot. Slots are sized at one per 1,022 fragments of the list, so they cannot run
//!    out and no contribution is dropped.
//! 6. `leaf resolve` (the means), then `mip` from the leaves up: opacity is the mean of the
//!    children's (the covered fraction) and colours stay premultiplied, so a plain mean over the 8
//!    children does not darken them with empty space; directional opacity is kept per axis (a
//!    ray along +a and −a composites opacity alike).
//!
//! The node pool and the leaf accumulators start from estimates; the GPU counts every tile
//! request and the host grows them (the pool at least doubling, since levels below the first
//! refusal are unknown) until a build fits.
//!
//! # Memory access
//!
//! The fragment list, occupancy bitmaps, child words, node values, cells and opacity and the leaf
//! accumulators are reached by buffer device address (`glsl/device_arrays.glsl`), so each is
//! bounded by the largest buffer ([`crate::vk::Gpu::max_buffer_bytes`]) rather than by
//! `maxStorageBufferRange` (`tests/limits.rs` builds past it). What a pass only reads, an earlier
//! pass having written it, it loads through storage texel buffer views (set
//! `VOXGI_OCTREE_TEXEL_SET` of `glsl/octree_common.glsl`), bounded by `maxTexelBufferElements`
//! and refused by name beyond: llvmpipe turns an addressed load into a loop over the lanes per
//! component and an image load into none. Writes and atomics stay addressed. Node values and
//! opacity move as 64-bit components for the same reason.
//!
//! Rejected, each measured on lavapipe: a 4-byte node per fragment stepped down one level per
//! level (O(fragments) per level); the node index kept after the build for every lookup by cell
//! (the walks from the root are not where a cone step's time goes); a 64-bit add taken back at
//! the limit instead of the count's CAS loop (a second saturating scheme for 10 % of the leaf
//! write).

mod build;
mod pipelines;
mod readback;
mod storage;
mod types;

pub use pipelines::OctreeBuilder;
pub use readback::OctreeData;
pub use storage::Octree;
pub use types::{
    DispatchArgs, LEAF_ACCUMULATOR_BYTES, NODE_BYTES, OctreeLevel, OctreePush, OctreeState, TILE_BYTES, node_bytes,
};
