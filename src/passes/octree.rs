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
//!    O(nodes) per level, not O(fragments)), `allocate` (a flagged node takes a tile from an
//!    atomic counter: one add per subgroup, each node's offset from a ballot), `args` (one
//!    invocation: the next level's node range and dispatch size) and `init` (clears the new
//!    level). Every dispatch but `begin` and `args` is `vkCmdDispatchIndirect` on arguments those
//!    two wrote on the GPU.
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

use std::sync::Arc;

use ash::vk;
use gpu_allocator::MemoryLocation;

use crate::error::{Error, Result};
use crate::gpu_constants::{
    CROWDED_LEAF_WORDS, LEAF_COUNT_LIMIT, NODE_FLAG, NODE_INDEX_LEVEL, OCTREE_MAX_LEVELS, OCTREE_WORKGROUP_SIZE,
};
use crate::passes::voxelize::{Attributes, VoxelGrid, VoxelOutput};
use crate::shaders;
use crate::vk::pipeline::{
    Descriptor, PassObjects, allocate_sets, binding, compute_bindings, descriptor_pool, push_descriptors,
    write_storage_buffers,
};
use crate::vk::{Access, Buffer, Gpu, PassList, TexelView, Use};

const MAX_LEVELS: usize = OCTREE_MAX_LEVELS as usize;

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
    /// Padding to the GLSL twin's size.
    pub pad2: u32,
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
    /// Device address of the leaves' mean emission (scenes that emit; else 0).
    pub leaf_emitted: u64,
    /// Device address of the node index: level `node_index_level`'s node per cell, in Morton
    /// order (`INVALID_NODE` where none).
    pub node_index: u64,
}

/// The device address shaders reach an octree array at (see glsl/device_arrays.glsl); every
/// array is a [`Buffer::device_array`], which has one.
fn address(buffer: &Buffer) -> u64 {
    buffer.device_address().unwrap_or(0)
}

/// The build's compute pipelines. Create once per device.
pub struct OctreeBuilder {
    gpu: Arc<Gpu>,
    _objects: PassObjects,
    pub(crate) set_layout: vk::DescriptorSetLayout,
    /// The pushed set of the octree's texel buffers (see `Octree::texel_descriptors`).
    pub(crate) texel_set_layout: vk::DescriptorSetLayout,
    layout: vk::PipelineLayout,
    begin: vk::Pipeline,
    occupancy: vk::Pipeline,
    occupancy_reduce: vk::Pipeline,
    flag: vk::Pipeline,
    allocate: vk::Pipeline,
    level_args: vk::Pipeline,
    init: vk::Pipeline,
    leaf_write: vk::Pipeline,
    leaf_write_crowded: vk::Pipeline,
    leaf_resolve: vk::Pipeline,
    mip: vk::Pipeline,
}

/// An octree's GPU buffers, bound to the fragment list of one [`VoxelGrid`].
pub struct Octree {
    gpu: Arc<Gpu>,
    /// log2 of the grid resolution: the leaves' level (the root is level 0).
    pub leaf_level: u32,
    /// Tiles of 8 nodes the node pool holds (plus the root).
    pub tile_capacity: u32,
    /// Leaves the accumulators hold.
    pub leaf_capacity: u32,
    fragment_capacity: u32,
    /// The fragments' attributes, which the leaves accumulate.
    attributes: Attributes,
    /// The statistics buffer of the grid the octree was created over, which identifies it
    /// (its fragment list may be given back and allocated again).
    grid_stats: vk::Buffer,
    /// The child words as a texel buffer, for passes that only read them (dropped before them).
    node_texels: TexelView,
    nodes: Buffer,
    cells: Buffer,
    /// The leaves' mean emission, which every radiance update adds (a word where the scene
    /// emits, else a placeholder word).
    leaf_emitted: Buffer,
    state: Buffer,
    /// What only the build and the brick fill use; `None` once released.
    scratch: Option<BuildScratch>,
    pool: vk::DescriptorPool,
    set: vk::DescriptorSet,
}

/// The arrays an octree build writes on its way to the child words and the bricks.
struct BuildScratch {
    /// The arrays that passes after their writer only read, as texel buffers (see
    /// `Octree::texel_descriptors`); dropped before the arrays they view.
    texels: ScratchTexels,
    values: Buffer,
    opacity: Buffer,
    leaf_count_albedo: Buffer,
    leaf_normal: Buffer,
    leaf_emission: Buffer,
    /// The accumulators of leaves that more fragments cross than a packed count holds.
    leaf_crowded: Buffer,
    /// One bit per fragment of the list, set where the fragment's leaf was crowded.
    crowded_fragments: Buffer,
    /// One bit per cell of every level above the leaves, set where a fragment lies: each
    /// level's flagging reads it instead of every fragment.
    occupancy: Buffer,
    /// The nodes of level `node_index_level(leaf_level)` by cell (see `NODE_INDEX_LEVEL`).
    node_index: Buffer,
}

/// Texel views of the build scratch, in the order of their bindings.
struct ScratchTexels {
    values: TexelView,
    opacity: TexelView,
    node_index: TexelView,
    leaf_count_albedo: TexelView,
    leaf_normal: TexelView,
    leaf_emission: TexelView,
}

impl BuildScratch {
    fn new(
        gpu: &Arc<Gpu>,
        node_capacity: u64,
        leaf_capacity: u32,
        leaf_level: u32,
        attributes: Attributes,
        fragment_capacity: u32,
    ) -> Result<Self> {
        let leaf_bytes = u64::from(leaf_capacity).max(1) * LEAF_ACCUMULATOR_BYTES;
        let occupancy_bytes = 4 * (0..leaf_level).map(|level| u64::from(occupancy_words(level))).sum::<u64>().max(1);
        for (what, bytes) in [
            ("octree node values in bytes", node_capacity * NODE_VALUE_BYTES),
            ("octree node opacity in bytes", node_capacity * NODE_OPACITY_BYTES),
            ("octree leaf accumulator in bytes", leaf_bytes),
        ] {
            gpu.check_buffer_size(what, bytes)?;
        }
        // Attributes the leaves do not accumulate get a placeholder word (see
        // OctreePush::attributes); the count and albedo sums are always there.
        let sum_bytes = |wanted: bool| if wanted { leaf_bytes } else { LEAF_ACCUMULATOR_BYTES };
        let values = Buffer::device_array(gpu, "octree values", node_capacity * NODE_VALUE_BYTES)?;
        let opacity = Buffer::device_array(gpu, "octree node opacity", node_capacity * NODE_OPACITY_BYTES)?;
        let leaf_count_albedo = Buffer::device_array(gpu, "octree leaf count+albedo", leaf_bytes)?;
        let leaf_normal = Buffer::device_array(gpu, "octree leaf normal", sum_bytes(attributes.normal))?;
        let leaf_emission = Buffer::device_array(gpu, "octree leaf emission", sum_bytes(attributes.emission))?;
        let crowded_bytes = u64::from(crowded_capacity(fragment_capacity).max(1)) * u64::from(CROWDED_LEAF_WORDS) * 8;
        let leaf_crowded = Buffer::device_array(gpu, "octree crowded leaves", crowded_bytes)?;
        let crowded_fragments = Buffer::device_array(
            gpu,
            "octree crowded fragments",
            u64::from(fragment_capacity.div_ceil(32).max(1)) * 4,
        )?;
        let node_index = Buffer::device_array(gpu, "octree node index", 4 << (3 * node_index_level(leaf_level)))?;
        // A leaf accumulator word is read as its two 32-bit fields.
        let words = |buffer: &Buffer, what| TexelView::new(buffer, what, vk::Format::R32G32_UINT, 8);
        let texels = ScratchTexels {
            values: TexelView::new(
                &values,
                "octree node values as texels",
                vk::Format::R32G32B32A32_UINT,
                NODE_VALUE_BYTES,
            )?,
            opacity: TexelView::new(&opacity, "octree node opacity as texels", vk::Format::R32_UINT, 4)?,
            node_index: TexelView::new(&node_index, "octree node index as texels", vk::Format::R32_UINT, 4)?,
            leaf_count_albedo: words(&leaf_count_albedo, "octree leaf accumulators as texels")?,
            leaf_normal: words(&leaf_normal, "octree leaf accumulators as texels")?,
            leaf_emission: words(&leaf_emission, "octree leaf accumulators as texels")?,
        };
        Ok(Self {
            texels,
            values,
            opacity,
            leaf_count_albedo,
            leaf_normal,
            leaf_emission,
            leaf_crowded,
            crowded_fragments,
            occupancy: Buffer::device_array(gpu, "octree occupancy", occupancy_bytes)?,
            node_index,
        })
    }

    fn buffers(&self) -> [&Buffer; 9] {
        [
            &self.values,
            &self.opacity,
            &self.leaf_count_albedo,
            &self.leaf_normal,
            &self.leaf_emission,
            &self.leaf_crowded,
            &self.crowded_fragments,
            &self.occupancy,
            &self.node_index,
        ]
    }
}

/// An octree read back to the host.
#[derive(Clone, Debug)]
pub struct OctreeData {
    /// log2 of the grid resolution.
    pub leaf_level: u32,
    /// The build's state as the GPU left it.
    pub state: OctreeState,
    /// Child word per node: an interior node's first child (0 for none), `LEAF_OCCUPIED` for a
    /// leaf that holds a fragment (0 for an empty one).
    pub nodes: Vec<u32>,
    /// Per node: premultiplied albedo + opacity, normal + opacity, premultiplied emission +
    /// opacity (each RGBA8), and the number of occupied leaves below.
    pub values: Vec<[u32; 4]>,
}

impl OctreeBuilder {
    /// Compiles the build's pipelines.
    pub fn new(gpu: &Arc<Gpu>) -> Result<Self> {
        let compute = vk::ShaderStageFlags::COMPUTE;
        let storage = vk::DescriptorType::STORAGE_BUFFER;
        let mut objects = PassObjects::new(gpu);
        let set_layout =
            objects.set_layout(&(0..BINDINGS).map(|i| binding(i, storage, 1, compute)).collect::<Vec<_>>())?;
        let texel_set_layout =
            objects.push_set_layout(&compute_bindings(&[vk::DescriptorType::STORAGE_TEXEL_BUFFER; TEXEL_BINDINGS]))?;
        let layout = objects.compute_layout(&[set_layout, texel_set_layout], size_of::<OctreePush>() as u32)?;
        let mut pipeline = |spirv| objects.compute(layout, spirv);
        let (begin, flag, allocate, level_args) = (
            pipeline(shaders::OCTREE_BEGIN_COMP)?,
            pipeline(shaders::OCTREE_FLAG_COMP)?,
            pipeline(shaders::OCTREE_ALLOCATE_COMP)?,
            pipeline(shaders::OCTREE_LEVEL_ARGS_COMP)?,
        );
        let (occupancy, occupancy_reduce) =
            (pipeline(shaders::OCTREE_OCCUPANCY_COMP)?, pipeline(shaders::OCTREE_OCCUPANCY_REDUCE_COMP)?);
        let (init, leaf_write, leaf_resolve, mip) = (
            pipeline(shaders::OCTREE_INIT_COMP)?,
            pipeline(shaders::OCTREE_LEAF_WRITE_COMP)?,
            pipeline(shaders::OCTREE_LEAF_RESOLVE_COMP)?,
            pipeline(shaders::OCTREE_MIP_COMP)?,
        );
        let leaf_write_crowded = pipeline(shaders::OCTREE_LEAF_WRITE_CROWDED_COMP)?;
        Ok(Self {
            gpu: gpu.clone(),
            _objects: objects,
            set_layout,
            texel_set_layout,
            layout,
            begin,
            occupancy,
            occupancy_reduce,
            flag,
            allocate,
            level_args,
            init,
            leaf_write,
            leaf_write_crowded,
            leaf_resolve,
            mip,
        })
    }

    /// Records the whole build of `octree` from the fragment list of `voxels` (the grid it was
    /// created over), which an earlier pass filled: one pass of `list` per step and level.
    pub fn record(&self, list: &mut PassList<'_>, octree: &Octree, voxels: &VoxelGrid) -> Result<()> {
        if voxels.stats_buffer().raw != octree.grid_stats {
            return Err(Error::InvalidArgument("the octree was created over a different voxel grid".into()));
        }
        let Some(fragments) = voxels.fragment_texels() else {
            return Err(Error::InvalidArgument(
                "the octree is built from the grid's fragment list, which was given back (VoxelGrid::restore_fragments)"
                    .into(),
            ));
        };
        let scratch = octree.scratch()?;
        let texels = octree.texel_descriptors(Some(fragments))?;
        let device = &self.gpu.device;
        let leaf_level = octree.leaf_level;
        let dispatch_offset = |level: u32| {
            (std::mem::offset_of!(OctreeState, level_dispatch) + level as usize * size_of::<DispatchArgs>()) as u64
        };
        let fragment_offset = std::mem::offset_of!(OctreeState, fragment_dispatch) as u64;
        let crowded_offset = std::mem::offset_of!(OctreeState, crowded_dispatch) as u64;
        // Every step reads and writes the build state and the tree; the list orders them.
        let uses = octree.build_uses(voxels, scratch);
        // The accumulators are cleared here rather than by the leaf level's init: a fill runs at
        // memory speed, and no leaf's child word is read before the leaf resolve writes it.
        let fills = [
            (&scratch.occupancy, 0),
            (&scratch.leaf_count_albedo, 0),
            (&scratch.leaf_normal, 0),
            (&scratch.leaf_emission, 0),
            (&scratch.leaf_crowded, 0),
            (&scratch.crowded_fragments, 0),
            (&scratch.node_index, INVALID_NODE),
        ];
        let cleared: Vec<Use> = fills.iter().map(|(buffer, _)| Use::buffer(buffer, Access::TransferWrite)).collect();
        list.pass("octree: clear scratch", &cleared, |cmd| {
            for (buffer, value) in fills {
                // SAFETY: every scratch array was created with TRANSFER_DST usage.
                unsafe { device.cmd_fill_buffer(cmd, buffer.raw, 0, vk::WHOLE_SIZE, value) };
            }
            Ok(())
        })?;
        let mut run = |name: &str, pipeline: vk::Pipeline, level: u32, dispatch: Dispatch| {
            list.pass(name, &uses, |cmd| {
                let push = octree.push(level, 0);
                // SAFETY: the pipeline and the set share the layout; the indirect offset lies
                // inside the state buffer, which was created with INDIRECT_BUFFER usage.
                unsafe {
                    device.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::COMPUTE, pipeline);
                    device.cmd_bind_descriptor_sets(
                        cmd,
                        vk::PipelineBindPoint::COMPUTE,
                        self.layout,
                        0,
                        &[octree.set],
                        &[],
                    );
                }
                push_descriptors(&self.gpu, cmd, vk::PipelineBindPoint::COMPUTE, (self.layout, 1), &texels);
                // SAFETY: as above.
                unsafe {
                    device.cmd_push_constants(
                        cmd,
                        self.layout,
                        vk::ShaderStageFlags::COMPUTE,
                        0,
                        bytemuck::bytes_of(&push),
                    );
                    match dispatch {
                        Dispatch::Indirect(offset) => device.cmd_dispatch_indirect(cmd, octree.state.raw, offset),
                        Dispatch::Groups(groups) => device.cmd_dispatch(cmd, groups, 1, 1),
                    }
                }
                Ok(())
            })
        };
        let one = Dispatch::Groups(1);
        let levels = Dispatch::Indirect;
        run("octree: begin", self.begin, 0, one)?;
        if leaf_level > 0 {
            run("octree: occupancy", self.occupancy, leaf_level, Dispatch::Indirect(fragment_offset))?;
            for level in (0..leaf_level - 1).rev() {
                let groups = occupancy_words(level).div_ceil(OCTREE_WORKGROUP_SIZE);
                run(&format!("octree L{level}: occupancy"), self.occupancy_reduce, level, Dispatch::Groups(groups))?;
            }
        }
        for level in 0..leaf_level {
            run(&format!("octree L{level}: flag"), self.flag, level, levels(dispatch_offset(level)))?;
            run(&format!("octree L{level}: allocate"), self.allocate, level, levels(dispatch_offset(level)))?;
            run(&format!("octree L{level}: args"), self.level_args, level, one)?;
            if level + 1 < leaf_level {
                run(&format!("octree L{}: init", level + 1), self.init, level + 1, levels(dispatch_offset(level + 1)))?;
            }
        }
        run("octree: leaf write", self.leaf_write, leaf_level, Dispatch::Indirect(fragment_offset))?;
        run("octree: crowded leaves", self.leaf_write_crowded, leaf_level, Dispatch::Indirect(crowded_offset))?;
        run("octree: leaf resolve", self.leaf_resolve, leaf_level, levels(dispatch_offset(leaf_level)))?;
        for level in (0..leaf_level).rev() {
            run(&format!("octree L{level}: mip"), self.mip, level, levels(dispatch_offset(level)))?;
        }
        Ok(())
    }
}

/// How a build step is dispatched.
#[derive(Clone, Copy)]
enum Dispatch {
    /// From the arguments at this offset of the state buffer, written on the GPU.
    Indirect(u64),
    /// This many workgroups.
    Groups(u32),
}

/// No node (the node index's empty entry); twin of `INVALID_NODE` in octree_nodes.glsl.
const INVALID_NODE: u32 = u32::MAX;

/// The level the node index lists, above the leaves (whose level is never initialised); twin of
/// `node_index_level` in octree_common.glsl.
fn node_index_level(leaf_level: u32) -> u32 {
    leaf_level.saturating_sub(1).min(NODE_INDEX_LEVEL)
}

/// Words of the occupancy bitmap of `level` (2^(3 level) bits, at least one word); twin of
/// `occupancy_words` in octree_common.glsl (at most 2^22 below OCTREE_MAX_LEVELS).
fn occupancy_words(level: u32) -> u32 {
    if level < 2 { 1 } else { 1 << (3 * level - 5) }
}

/// Bytes of a leaf's accumulator for each attribute (one 64-bit word, see `LEAF_COUNT_BITS`).
pub const LEAF_ACCUMULATOR_BYTES: u64 = 8;

/// Crowded slots for a fragment list of `fragment_capacity` (twin of `crowded_capacity` in
/// glsl/leaf_accumulator.glsl): a leaf takes one only when more
/// fragments reach it than its packed count holds, so each slot stands for more than
/// `LEAF_COUNT_LIMIT` of the fragments and they cannot run out.
fn crowded_capacity(fragment_capacity: u32) -> u32 {
    fragment_capacity / LEAF_COUNT_LIMIT
}

/// Bytes of a node's child word.
const CHILD_WORD_BYTES: u64 = 4;

/// Bytes of a node's values (four RGBA8 or count words): build scratch.
const NODE_VALUE_BYTES: u64 = 16;

/// Bytes of a node's directional opacity (8 bits per axis, see glsl/opacity.glsl): build scratch.
const NODE_OPACITY_BYTES: u64 = 4;

/// Bytes per node that tracing reads: the child word; each tile of 8 nodes adds `TILE_BYTES`
/// (see [`node_bytes`]). Values and opacity live in the bricks.
pub const NODE_BYTES: u64 = CHILD_WORD_BYTES;

/// Bytes per tile of 8 nodes: its parent's packed cell, from which its nodes' cells follow.
pub const TILE_BYTES: u64 = 4;

/// Nodes in `tiles` tiles and the root.
fn node_capacity(tiles: u32) -> u64 {
    1 + 8 * u64::from(tiles)
}

/// Memory `node_count` nodes take (the root and whole tiles), without the leaves' emission of
/// scenes that emit.
pub fn node_bytes(node_count: u64) -> u64 {
    node_count * NODE_BYTES + node_count.saturating_sub(1) / 8 * TILE_BYTES
}

/// Storage buffers of the build's descriptor set (see octree_common.glsl); the arrays are reached
/// by address, or read through the texel set.
const BINDINGS: u32 = 2;

/// Texel buffers of the pushed set (see `Octree::texel_descriptors`).
const TEXEL_BINDINGS: usize = 8;

impl Octree {
    /// Allocates an octree with room for `tile_capacity` tiles and `leaf_capacity` leaves over
    /// `voxels`' fragment list.
    pub fn new(
        gpu: &Arc<Gpu>,
        builder: &OctreeBuilder,
        voxels: &VoxelGrid,
        tile_capacity: u32,
        leaf_capacity: u32,
    ) -> Result<Self> {
        let (VoxelOutput::FragmentList { capacity: fragment_capacity }, Some(_)) =
            (voxels.output, voxels.fragment_buffer())
        else {
            return Err(Error::InvalidArgument("the octree is built from a fragment list, not dense output".into()));
        };
        let resolution = voxels.grid.resolution;
        if !resolution.is_power_of_two() {
            return Err(Error::InvalidArgument(format!(
                "the octree needs a power-of-two grid resolution, not {resolution}"
            )));
        }
        let leaf_level = resolution.trailing_zeros();
        let node_capacity = node_capacity(tile_capacity);
        let attributes = voxels.attributes;
        let emission = attributes.emission;
        let scratch = BuildScratch::new(gpu, node_capacity, leaf_capacity, leaf_level, attributes, fragment_capacity)?;
        let nodes = Buffer::device_array(gpu, "octree nodes", node_capacity * CHILD_WORD_BYTES)?;
        let cells = Buffer::device_array(gpu, "octree tile cells", u64::from(tile_capacity).max(1) * TILE_BYTES)?;
        let emitted_bytes = if emission { u64::from(leaf_capacity).max(1) * 4 } else { 4 };
        let leaf_emitted = Buffer::device_array(gpu, "octree leaf emitted", emitted_bytes)?;
        let state = Buffer::new(
            gpu,
            "octree state",
            size_of::<OctreeState>() as u64,
            // The radiance passes and light injection read it as a uniform block.
            vk::BufferUsageFlags::STORAGE_BUFFER
                | vk::BufferUsageFlags::INDIRECT_BUFFER
                | vk::BufferUsageFlags::UNIFORM_BUFFER,
            MemoryLocation::GpuToCpu,
        )?;
        let device = &gpu.device;
        let pool = descriptor_pool(
            device,
            1,
            &[vk::DescriptorPoolSize { ty: vk::DescriptorType::STORAGE_BUFFER, descriptor_count: BINDINGS }],
        )?;
        let mut octree = Self {
            gpu: gpu.clone(),
            leaf_level,
            tile_capacity,
            leaf_capacity,
            fragment_capacity,
            attributes,
            grid_stats: voxels.stats_buffer().raw,
            node_texels: TexelView::new(
                &nodes,
                "octree child words as texels",
                vk::Format::R32_UINT,
                CHILD_WORD_BYTES,
            )?,
            nodes,
            cells,
            leaf_emitted,
            state,
            scratch: Some(scratch),
            pool,
            set: vk::DescriptorSet::null(),
        };
        octree.set = allocate_sets(device, pool, &[builder.set_layout])?[0];
        let buffers = [voxels.stats_buffer(), &octree.state];
        write_storage_buffers(device, octree.set, &buffers);
        Ok(octree)
    }

    /// The push constants of a build or brick pass on `level`: the capacities and the arrays'
    /// addresses (the build reads the fragment list through the texel set).
    pub fn push(&self, level: u32, brick_flags: u32) -> OctreePush {
        // Released scratch reads as address 0: no pass that runs without it reads those arrays.
        let scratch = |array: fn(&BuildScratch) -> &Buffer| self.scratch.as_ref().map_or(0, |s| address(array(s)));
        OctreePush {
            level,
            leaf_level: self.leaf_level,
            tile_capacity: self.tile_capacity,
            fragment_capacity: self.fragment_capacity,
            leaf_capacity: self.leaf_capacity,
            brick_flags,
            attributes: self.attributes.flags(),
            pad2: 0,
            nodes: address(&self.nodes),
            occupancy: scratch(|s| &s.occupancy),
            node_values: scratch(|s| &s.values),
            leaf_count_albedo: scratch(|s| &s.leaf_count_albedo),
            leaf_normal: scratch(|s| &s.leaf_normal),
            leaf_emission: scratch(|s| &s.leaf_emission),
            leaf_crowded: scratch(|s| &s.leaf_crowded),
            crowded_fragments: scratch(|s| &s.crowded_fragments),
            node_cells: address(&self.cells),
            node_opacity: scratch(|s| &s.opacity),
            leaf_emitted: address(&self.leaf_emitted),
            node_index: scratch(|s| &s.node_index),
        }
    }

    /// The build scratch, or an error naming why a pass that needs it cannot run.
    fn scratch(&self) -> Result<&BuildScratch> {
        self.scratch.as_ref().ok_or_else(|| {
            Error::InvalidArgument(
                "the octree's build scratch was released (Octree::release_scratch); restore it to build again".into(),
            )
        })
    }

    /// Gives back the build scratch (node values and opacity, leaf accumulators, occupancy
    /// bitmaps) once the build and its brick fill have completed: tracing, light injection and
    /// the radiance filter read none of it. [`Octree::restore_scratch`] brings it back for
    /// another build.
    pub fn release_scratch(&mut self) {
        self.scratch = None;
    }

    /// Allocates the build scratch again after [`Octree::release_scratch`] (a no-op while it
    /// is held), so that the octree can be built once more.
    pub fn restore_scratch(&mut self) -> Result<()> {
        if self.scratch.is_none() {
            let node_capacity = node_capacity(self.tile_capacity);
            self.scratch = Some(BuildScratch::new(
                &self.gpu,
                node_capacity,
                self.leaf_capacity,
                self.leaf_level,
                self.attributes,
                self.fragment_capacity,
            )?);
        }
        Ok(())
    }

    /// Whether the build scratch is held (see [`Octree::release_scratch`]).
    pub fn has_scratch(&self) -> bool {
        self.scratch.is_some()
    }

    /// Device address of the child words, for passes that traverse the octree (see
    /// glsl/device_arrays.glsl).
    pub fn node_address(&self) -> u64 {
        address(&self.nodes)
    }

    /// Device address of the leaves' mean emission (a placeholder word for scenes that do not
    /// emit), for the radiance update.
    pub fn leaf_emitted_address(&self) -> u64 {
        address(&self.leaf_emitted)
    }

    /// Device address of the tiles' parent cells, from which every node's cell follows (see
    /// `node_cell` in glsl/octree_nodes.glsl).
    pub fn node_cell_address(&self) -> u64 {
        address(&self.cells)
    }

    /// The most nodes an octree can hold on `gpu`: its largest per-node array, the values, must
    /// fit one buffer.
    pub fn max_nodes(gpu: &Gpu) -> u64 {
        gpu.max_buffer_bytes / NODE_VALUE_BYTES
    }

    /// What every build step reads and writes.
    fn build_uses<'a>(&'a self, voxels: &'a VoxelGrid, scratch: &'a BuildScratch) -> Vec<Use<'a>> {
        let mut uses = vec![
            Use::buffer(voxels.stats_buffer(), Access::ComputeWrite),
            Use::buffer(&self.state, Access::IndirectArgs),
        ];
        uses.extend(voxels.fragment_buffer().map(|fragments| Use::buffer(fragments, Access::ComputeRead)));
        let written = [&self.nodes, &self.state, &self.cells, &self.leaf_emitted].into_iter().chain(scratch.buffers());
        uses.extend(written.map(|buffer| Use::buffer(buffer, Access::ComputeWrite)));
        uses
    }

    /// What a pass that traverses the finished tree (child words, cells, leaf emission, state)
    /// declares.
    pub fn read_uses(&self) -> [Use<'_>; 5] {
        [
            Use::buffer(&self.nodes, Access::ComputeRead),
            Use::buffer(&self.cells, Access::ComputeRead),
            Use::buffer(&self.leaf_emitted, Access::ComputeRead),
            Use::buffer(&self.state, Access::ComputeRead),
            Use::buffer(&self.state, Access::IndirectArgs),
        ]
    }

    /// What the brick fill declares: the finished tree and the node values and opacity it
    /// turns into bricks (an error once the scratch is released).
    pub(crate) fn brick_fill_uses(&self) -> Result<Vec<Use<'_>>> {
        let scratch = self.scratch()?;
        let mut uses = self.read_uses().to_vec();
        uses.extend([&scratch.values, &scratch.opacity].map(|buffer| Use::buffer(buffer, Access::ComputeRead)));
        Ok(uses)
    }

    /// The octree's texel buffers, bindings 0, 1, 2, ... of the set that passes reading them
    /// push (glsl/octree_common.glsl, `VOXGI_OCTREE_TEXEL_SET`): child words, node values, node
    /// opacity (the brick fill reads these three), node index, the three leaf accumulators and,
    /// with `fragments`, the fragment list. An error once the scratch is released.
    pub(crate) fn texel_descriptors<'a>(&'a self, fragments: Option<&'a TexelView>) -> Result<Vec<Descriptor<'a>>> {
        let texels = &self.scratch()?.texels;
        let mut descriptors: Vec<Descriptor> = [
            &self.node_texels,
            &texels.values,
            &texels.opacity,
            &texels.node_index,
            &texels.leaf_count_albedo,
            &texels.leaf_normal,
            &texels.leaf_emission,
        ]
        .into_iter()
        .map(Descriptor::Texels)
        .collect();
        descriptors.extend(fragments.map(Descriptor::Texels));
        Ok(descriptors)
    }

    /// The child words as a texel buffer, for passes that read them after the build.
    pub(crate) fn child_word_texels(&self) -> &TexelView {
        &self.node_texels
    }

    /// Child words, one per node (for passes that traverse the octree).
    pub fn node_buffer(&self) -> &Buffer {
        &self.nodes
    }

    /// The build state, whose per-level ranges and dispatch arguments later passes reuse.
    pub fn state_buffer(&self) -> &Buffer {
        &self.state
    }

    /// The build state after the last completed build.
    pub fn read_state(&self) -> Result<OctreeState> {
        Ok(self.state.read::<OctreeState>()?.first().copied().unwrap_or_default())
    }

    /// GPU memory of what tracing reads: the child words, tile cells, leaf emission and the
    /// build state (the rest is [`Octree::scratch_bytes`]).
    pub fn bytes(&self) -> u64 {
        self.nodes.size + self.cells.size + self.leaf_emitted.size + self.state.size
    }

    /// The build's descriptor set, for passes that read the octree through the same bindings
    /// (glsl/octree_common.glsl).
    pub(crate) fn descriptor_set(&self) -> vk::DescriptorSet {
        self.set
    }

    /// GPU memory of the build scratch: node values and opacity, leaf accumulators and
    /// occupancy bitmaps (0 once released).
    pub fn scratch_bytes(&self) -> u64 {
        self.scratch.as_ref().map_or(0, |scratch| scratch.buffers().iter().map(|b| b.size).sum())
    }

    /// Reads the nodes in use and their values back (after the build completed, while the
    /// scratch is held).
    pub fn download(&self) -> Result<OctreeData> {
        let scratch = self.scratch()?;
        let state = self.read_state()?;
        let used = node_capacity(state.tile_count.min(self.tile_capacity)) as usize;
        let mut nodes: Vec<u32> = self.nodes.download()?;
        let mut values: Vec<[u32; 4]> = scratch.values.download()?;
        nodes.truncate(used);
        values.truncate(used);
        for word in &mut nodes {
            *word &= !NODE_FLAG;
        }
        Ok(OctreeData { leaf_level: self.leaf_level, state, nodes, values })
    }
}

impl Drop for Octree {
    fn drop(&mut self) {
        // SAFETY: the owner guarantees no submission using the set is pending.
        unsafe { self.gpu.device.destroy_descriptor_pool(self.pool, None) };
    }
}

impl OctreeData {
    /// Nodes that cover at least one occupied leaf as tracing sees them (a nonzero child
    /// word), per level: (cell coordinates at that level, node index).
    pub fn occupied_nodes(&self) -> Vec<Vec<([u32; 3], usize)>> {
        let mut levels = vec![Vec::new(); self.leaf_level as usize + 1];
        let mut stack = vec![(0usize, [0u32; 3], 0u32)];
        while let Some((node, cell, level)) = stack.pop() {
            if self.nodes.get(node).is_none_or(|&word| word == 0) {
                continue;
            }
            levels[level as usize].push((cell, node));
            let child = self.nodes[node] as usize;
            if child == 0 || level == self.leaf_level {
                continue;
            }
            for octant in 0..8u32 {
                let sub =
                    [cell[0] * 2 + (octant & 1), cell[1] * 2 + (octant >> 1 & 1), cell[2] * 2 + (octant >> 2 & 1)];
                stack.push((child + octant as usize, sub, level + 1));
            }
        }
        levels
    }

    /// Nodes allocated at each level (occupied or not).
    pub fn level_sizes(&self) -> Vec<u32> {
        self.state.levels[..=self.leaf_level as usize].iter().map(|l| l.node_count).collect()
    }

    /// Unpacked value of a node: (premultiplied albedo rgb, opacity).
    pub fn albedo(&self, node: usize) -> [f32; 4] {
        unpack_unorm4x8(self.values[node][0])
    }

    /// The node's mean normal in offset binary, unpacked from RGBA8.
    pub fn normal(&self, node: usize) -> [f32; 4] {
        unpack_unorm4x8(self.values[node][1])
    }

    /// The node's mean emission relative to the scene's brightest emitter, unpacked from RGBA8.
    pub fn emission(&self, node: usize) -> [f32; 4] {
        unpack_unorm4x8(self.values[node][2])
    }
}

fn unpack_unorm4x8(packed: u32) -> [f32; 4] {
    [0, 1, 2, 3].map(|i| ((packed >> (8 * i)) & 0xff) as f32 / 255.0)
}
