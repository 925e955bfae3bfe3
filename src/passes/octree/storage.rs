//! An octree's storage: the nodes tracing reads and the build scratch, their capacities and
//! the uses and descriptors passes that read them declare.

use std::sync::Arc;

use ash::vk;
use gpu_allocator::MemoryLocation;

use super::pipelines::OctreeBuilder;
use super::types::*;
use crate::error::{Error, Result};
use crate::gpu_constants::{CROWDED_LEAF_WORDS, OCTREE_WORKGROUP_SIZE};
use crate::passes::voxelize::{Attributes, VoxelGrid, VoxelOutput};
use crate::vk::pipeline::{Descriptor, allocate_sets, descriptor_pool, write_storage_buffers};
use crate::vk::{Access, Buffer, Gpu, TexelView, Use};

/// An octree's GPU buffers, bound to the fragment list of one [`VoxelGrid`].
pub struct Octree {
    pub(super) gpu: Arc<Gpu>,
    /// log2 of the grid resolution: the leaves' level (the root is level 0).
    pub leaf_level: u32,
    /// Tiles of 8 nodes the node pool holds (plus the root).
    pub tile_capacity: u32,
    /// Leaves the accumulators hold.
    pub leaf_capacity: u32,
    pub(super) fragment_capacity: u32,
    /// The fragments' attributes, which the leaves accumulate.
    pub(super) attributes: Attributes,
    /// The statistics buffer of the grid the octree was created over, which identifies it
    /// (its fragment list may be given back and allocated again).
    pub(super) grid_stats: vk::Buffer,
    /// The child words as a texel buffer, for passes that only read them (dropped before them).
    pub(super) node_texels: TexelView,
    pub(super) nodes: Buffer,
    pub(super) cells: Buffer,
    /// The leaves' mean emission, which every radiance update adds (a word each where the
    /// scene emits), then, where kept (`keeps_surfaces`), each leaf's mean albedo and normal
    /// (RGBA8, two words), for light bounced between the voxels; a placeholder word where
    /// neither.
    pub(super) leaf_emitted: Buffer,
    pub(super) keeps_surfaces: bool,
    pub(super) state: Buffer,
    /// What only the build and the brick fill use; `None` once released.
    pub(super) scratch: Option<BuildScratch>,
    pub(super) pool: vk::DescriptorPool,
    pub(super) set: vk::DescriptorSet,
}

/// The arrays an octree build writes on its way to the child words and the bricks.
pub(super) struct BuildScratch {
    /// The arrays that passes after their writer only read, as texel buffers (see
    /// `Octree::texel_descriptors`); dropped before the arrays they view.
    pub(super) texels: ScratchTexels,
    pub(super) values: Buffer,
    pub(super) opacity: Buffer,
    pub(super) leaf_count_albedo: Buffer,
    pub(super) leaf_normal: Buffer,
    pub(super) leaf_emission: Buffer,
    /// The accumulators of leaves that more fragments cross than a packed count holds.
    pub(super) leaf_crowded: Buffer,
    /// One bit per fragment of the list, set where the fragment's leaf was crowded.
    pub(super) crowded_fragments: Buffer,
    /// One bit per cell of every level above the leaves, set where a fragment lies: each
    /// level's flagging reads it instead of every fragment.
    pub(super) occupancy: Buffer,
    /// The nodes of level `node_index_level(leaf_level)` by cell (see `NODE_INDEX_LEVEL`).
    pub(super) node_index: Buffer,
    /// Per workgroup of a level's flag and allocate dispatches: the nodes it flagged, then the
    /// first tile they take (glsl/octree_tile_offsets.comp).
    pub(super) group_tiles: Buffer,
}

/// Texel views of the build scratch, in the order of their bindings.
pub(super) struct ScratchTexels {
    pub(super) values: TexelView,
    pub(super) opacity: TexelView,
    pub(super) node_index: TexelView,
    pub(super) leaf_count_albedo: TexelView,
    pub(super) leaf_normal: TexelView,
    pub(super) leaf_emission: TexelView,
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
        // A level holds at most the pool's nodes.
        let group_tiles = Buffer::device_array(
            gpu,
            "octree group tiles",
            4 * node_capacity.div_ceil(u64::from(OCTREE_WORKGROUP_SIZE)),
        )?;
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
            group_tiles,
        })
    }

    fn buffers(&self) -> [&Buffer; 10] {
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
            &self.group_tiles,
        ]
    }
}

impl Octree {
    /// Allocates an octree with room for `tile_capacity` tiles and `leaf_capacity` leaves over
    /// `voxels`' fragment list; with `keeps_surfaces`, each leaf's mean albedo and normal are
    /// kept after the build (8 bytes a leaf), which light bounced between the voxels reads
    /// (`voxels` must then accumulate albedo and normals).
    pub fn new(
        gpu: &Arc<Gpu>,
        builder: &OctreeBuilder,
        voxels: &VoxelGrid,
        (tile_capacity, leaf_capacity): (u32, u32),
        keeps_surfaces: bool,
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
        if keeps_surfaces && !(attributes.albedo && attributes.normal) {
            return Err(Error::InvalidArgument(
                "an octree that keeps its leaves' surfaces needs a grid that accumulates albedo and normals".into(),
            ));
        }
        // The emission's words, then the surfaces' (leaf_surface_word in octree_common.glsl).
        let emitted_bytes = if emission { u64::from(leaf_capacity) * 4 } else { 0 };
        let surface_bytes = if keeps_surfaces { u64::from(leaf_capacity) * 8 } else { 0 };
        let leaf_emitted =
            Buffer::device_array(gpu, "octree leaf emission and surfaces", (emitted_bytes + surface_bytes).max(4))?;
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
            keeps_surfaces,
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
            keeps_surfaces: u32::from(self.keeps_surfaces),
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
    pub(super) fn scratch(&self) -> Result<&BuildScratch> {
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

    /// Whether the leaves' surfaces are kept (see [`Octree::new`]).
    pub fn keeps_surfaces(&self) -> bool {
        self.keeps_surfaces
    }

    /// Device address of the leaves' surfaces (two RGBA8 words a leaf: mean albedo, mean
    /// normal × 0.5 + 0.5), where kept: they follow the leaves' emission words.
    pub fn leaf_surface_address(&self) -> u64 {
        let emission_words = if self.attributes.emission { u64::from(self.leaf_capacity) } else { 0 };
        address(&self.leaf_emitted) + 4 * emission_words
    }

    /// The leaves' emission and surface words (see [`Octree::leaf_surface_address`]), for
    /// readback.
    pub fn leaf_words(&self) -> &Buffer {
        &self.leaf_emitted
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

    /// What a pass that traverses the finished tree (child words, cells, leaf emission and
    /// surfaces, state) declares.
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

    /// What the build pushes: the texel buffers with the fragment list, then the per-workgroup
    /// tile counts (`GROUP_TILES` in glsl/octree_common.glsl).
    pub(super) fn build_descriptors<'a>(&'a self, fragments: &'a TexelView) -> Result<Vec<Descriptor<'a>>> {
        let mut descriptors = self.texel_descriptors(Some(fragments))?;
        descriptors.push(Descriptor::Storage(&self.scratch()?.group_tiles));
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

    /// GPU memory of what tracing reads: the child words, tile cells, leaf emission (and
    /// surfaces, where kept) and the build state (the rest is [`Octree::scratch_bytes`]).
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
}

impl Drop for Octree {
    fn drop(&mut self) {
        // SAFETY: the owner guarantees no submission using the set is pending.
        unsafe { self.gpu.device.destroy_descriptor_pool(self.pool, None) };
    }
}
