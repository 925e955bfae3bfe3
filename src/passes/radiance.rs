//! Radiance storage and its filter (`glsl/radiance_*.comp`): per-voxel accumulators that light
//! injection fills ([`crate::passes::inject`]), each leaf's resolved radiance plus its
//! emission, filtered up the levels premultiplied by opacity like the albedo. Lookups through
//! the one sampling interface then return filtered radiance and opacity at any level.
//!
//! **Anisotropic** by default: every value is kept for the six axis directions, a parent
//! compositing its two children along each direction front to back and averaging the four pairs
//! (`glsl/opacity.glsl`), so a one-voxel wall stays opaque along its normal at every level where
//! an 8-child mean fades it to ½, ¼, … The isotropic filter (one plain mean) is an option.
//!
//! Filtered values live where the sampling interface reads them: the octree's radiance bricks
//! (RGBA16F, the six faces side by side, the layout of [`crate::passes::bricks`]) or, for the
//! dense grid, a **lattice atlas**, every level's corner lattice in one 3D image, so both are one
//! hardware trilinear fetch per face. The brick fill finds a node's 4³ surrounding cells as the
//! geometry brick fill does and reads the child words, leaf and interior radiance through storage
//! texel buffers. Each face is a dispatch of a pipeline specialized for it (`BRICK_FACES`,
//! `BRICK_FACE`, `BRICK_FROM_LEAVES`; the mips `MIP_FACES`, `MIP_FROM_LEAVES`; the dense lattice
//! `LATTICE_FROM_LEAVES`), so its loops unroll with constant indices and the block stays in
//! registers, which llvmpipe does not do for arrays indexed at run time.
//!
//! **Packed radiance** ([`crate::gi::RenderSettings::packed_radiance`]; octree, anisotropic):
//! the bricks hold the premultiplied colour alone in R11G11B10F (`PACKED_RADIANCE_FORMAT`, 4
//! bytes a texel instead of 8), since a face's opacity is the same along +a and −a and the
//! directional opacity bricks already hold it per axis. The packed fill premultiplies each
//! sample's colour by the opacity brick's 8-bit value, not its own float opacity, so a colour
//! vanishes wherever its opacity is 0, and a face whose filtered opacity is 0 adds no colour
//! (`glsl/cone_octree.glsl`): without that guard a colour was divided by another face's small
//! opacity.
//!
//! After a dynamic object moved, with sums kept per view, a pass per level lists the nodes whose
//! cell (widened by one cell of its level) meets the box of the leaves the update reached, and
//! the resolve, emission, mip and brick passes dispatch indirectly over those lists alone.

use std::ops::Range;
use std::sync::Arc;

use ash::vk;
use gpu_allocator::MemoryLocation;

use crate::error::{Error, Result};
use crate::gpu_constants::{CHANGED_LEVEL_ARGS_WORD, CHANGED_NODES_WORD, RADIANCE_CHANGED_ONLY};
#[cfg(doc)]
use crate::gpu_constants::{INJECT_MARK_CHANGED, INJECT_TAKE_BACK};
use crate::gpu_constants::{OCTREE_MAX_LEVELS, OPACITY_FACES};
use crate::passes::bricks::BrickPool;
use crate::passes::dense_mips::{DenseLattice, FacePyramids, LatticeFill, LatticeSource};
use crate::passes::octree::{DispatchArgs, Octree, OctreeState};
pub use crate::passes::radiance_push::RadiancePush;
use crate::passes::voxelize::VoxelGrid;
use crate::shaders;
use crate::vk::pipeline::{
    Bound, Groups, LazyPipelines, PassObjects, bind, binding, compute_bindings, dispatch, sampler,
    specialized_compute_pipeline,
};
use crate::vk::{Access, Buffer, Gpu, Image, PassList, TexelView, Use};

/// Radiance images hold half floats: 5.5e-4 relative precision, values up to 65504, radiance and
/// opacity in one fetch. Chosen by measurement (`voxgi bench --what radiance`): RGBA8 bands
/// visibly; R11G11B10F holds no opacity (see [`PACKED_RADIANCE_FORMAT`]).
pub const RADIANCE_FORMAT: vk::Format = vk::Format::R16G16B16A16_SFLOAT;

/// Packed radiance bricks (`RenderSettings::packed_radiance`): premultiplied colour alone in 32
/// bits (6-bit mantissas for red and green, 5 for blue), half the bricks' memory. A face's
/// opacity is the same seen along +a and -a, so the cones read it from the octree's opacity
/// bricks, which have the layout of one face (see the module docs).
pub const PACKED_RADIANCE_FORMAT: vk::Format = vk::Format::B10G11R11_UFLOAT_PACK32;

/// Directions of anisotropic radiance (see [`OPACITY_FACES`]).
pub const ANISOTROPIC_FACES: u32 = OPACITY_FACES;

/// Per-slot sums of injected radiance (times area weight) and of the weights, in `sets` sets of
/// `slots` each: one set of floats that every light's views add to in turn (cleared before
/// each light), or one set per light view in 64-bit fixed point (`fixed_point`), kept between
/// updates: only the views whose maps changed are injected again, and where a view was drawn
/// again in part, only that part's old contributions are taken back out (exactly: integer sums
/// do not depend on their order) and its new ones added.
pub struct Accumulators {
    /// Σ weight × red.
    pub red: Buffer,
    /// Σ weight × green.
    pub green: Buffer,
    /// Σ weight × blue.
    pub blue: Buffer,
    /// Σ weight.
    pub weight: Buffer,
    /// Slots per set (a leaf or voxel each).
    pub slots: u64,
    /// Sets of `slots`.
    pub sets: u32,
    /// The octree's nodes (0 for the dense grid).
    pub nodes: u64,
    /// 64-bit fixed-point sums (the octree's, kept per view) rather than floats.
    pub fixed_point: bool,
    /// Per set kept per view, the revision of the view's maps it was injected from (0: none);
    /// the renderer keeps it.
    pub injected: Vec<u64>,
    /// With fixed-point sums (the octree's): the box of the leaves whose sums changed since the
    /// last update (six words, min xyz then max xyz in leaf cells; empty: min above max), which
    /// injection passes with [`INJECT_MARK_CHANGED`] grow, then per level the dispatch and count
    /// of the nodes an update over the changed leaves recomputes and, from word
    /// [`CHANGED_NODES_WORD`], those nodes, each level's from its first node's index
    /// (glsl/radiance_types.glsl).
    pub changed: Option<Buffer>,
}

/// The box of changed leaves when none changed: min above max.
const NO_CHANGED_LEAVES: [u32; 6] = [u32::MAX, u32::MAX, u32::MAX, 0, 0, 0];

/// [`Accumulators::changed`] for an octree of `nodes` nodes, the box empty.
fn changed_leaves(gpu: &Arc<Gpu>, nodes: u64) -> Result<Buffer> {
    let name = "changed leaves and nodes";
    let bytes = (u64::from(CHANGED_NODES_WORD) + nodes) * 4;
    gpu.check_buffer_size(name, bytes)?;
    let usage = vk::BufferUsageFlags::STORAGE_BUFFER
        | vk::BufferUsageFlags::SHADER_DEVICE_ADDRESS
        | vk::BufferUsageFlags::INDIRECT_BUFFER
        | vk::BufferUsageFlags::TRANSFER_DST;
    let changed = Buffer::new(gpu, name, bytes, usage, MemoryLocation::GpuOnly)?;
    gpu.submit_and_wait(|cmd| {
        // SAFETY: the buffer was created with TRANSFER_DST and holds the box's six words.
        unsafe { forget_changes(&gpu.device, cmd, &changed) };
        Ok(())
    })?;
    Ok(changed)
}

/// Records the emptying of `changed`'s box.
///
/// # Safety
/// `cmd` is recording outside a render pass; `changed` was created with TRANSFER_DST and is
/// at least 24 bytes.
unsafe fn forget_changes(device: &ash::Device, cmd: vk::CommandBuffer, changed: &Buffer) {
    // SAFETY: as the caller guarantees.
    unsafe {
        device.cmd_fill_buffer(cmd, changed.raw, 0, 12, NO_CHANGED_LEAVES[0]);
        device.cmd_fill_buffer(cmd, changed.raw, 12, 12, NO_CHANGED_LEAVES[3]);
    }
}

impl Accumulators {
    /// `nodes`: the octree's node count, which the fixed-point sums' lists of changed nodes
    /// take (0 for the dense grid, which has no such sums).
    fn new(gpu: &Arc<Gpu>, slots: u64, sets: u32, fixed_point: bool, nodes: u64) -> Result<Self> {
        let element: u64 = if fixed_point { 8 } else { 4 };
        let bytes = slots.max(1) * u64::from(sets.max(1)) * element;
        gpu.check_storage_range("radiance accumulator in bytes", bytes)?;
        let usage = vk::BufferUsageFlags::STORAGE_BUFFER | vk::BufferUsageFlags::TRANSFER_DST;
        let buffer = |name: &str| Buffer::new(gpu, name, bytes, usage, MemoryLocation::GpuOnly);
        Ok(Self {
            red: buffer("radiance sum red")?,
            green: buffer("radiance sum green")?,
            blue: buffer("radiance sum blue")?,
            weight: buffer("radiance weight")?,
            slots: slots.max(1),
            sets: sets.max(1),
            fixed_point,
            injected: vec![0; sets.max(1) as usize],
            nodes,
            changed: fixed_point.then(|| changed_leaves(gpu, nodes)).transpose()?,
        })
    }

    /// Red, green, blue and weight, in binding order.
    pub fn buffers(&self) -> [&Buffer; 4] {
        [&self.red, &self.green, &self.blue, &self.weight]
    }

    /// The address of [`Accumulators::changed`] for [`RadiancePush::changed_box`], 0 without it.
    pub fn changed_box_address(&self) -> Result<u64> {
        self.changed.as_ref().map_or(Ok(0), Buffer::device_address)
    }

    /// GPU memory they hold, with the changed leaves and nodes.
    pub fn bytes(&self) -> u64 {
        self.buffers().iter().map(|b| b.size).sum::<u64>() + self.changed.as_ref().map_or(0, |b| b.size)
    }
}

/// The octree's radiance: an RGBA32F value per leaf, `faces` per interior node, and a brick per
/// interior node and face (faces side by side along x).
pub struct OctreeRadiance {
    gpu: Arc<Gpu>,
    /// Directions per value: 6 (anisotropic) or 1 (isotropic).
    pub faces: u32,
    /// The leaf and interior radiance as texel buffers, which the mip and the brick fill read
    /// (see radiance_octree.glsl); dropped before the arrays they view.
    texels: [TexelView; 2],
    /// Premultiplied radiance and opacity per leaf.
    pub leaf_radiance: Buffer,
    /// `faces` values per interior node.
    pub interior_radiance: Buffer,
    /// Injection's sums before the resolve.
    pub accumulators: Accumulators,
    /// What cone tracing samples: a brick per interior node and face, [`RADIANCE_FORMAT`] or
    /// (when `packed`) [`PACKED_RADIANCE_FORMAT`].
    pub bricks: Image,
    /// The bricks hold colour alone; the opacity comes from the octree's opacity bricks.
    pub packed: bool,
    sampler: vk::Sampler,
}

/// The dense grid's radiance: an RGBA16F image of the leaves, per face a pyramid of cell values
/// from level leaf_level - 1 up, and their lattice atlas.
pub struct DenseRadiance {
    gpu: Arc<Gpu>,
    /// Directions per value: 6 (anisotropic) or 1 (isotropic).
    pub faces: u32,
    /// Radiance of every leaf voxel.
    pub leaves: Image,
    /// Per face, the filtered levels.
    pub face_pyramids: FacePyramids,
    /// What cone tracing samples (dense_lattice.glsl).
    pub lattice: DenseLattice,
    /// Injection's sums before the resolve.
    pub accumulators: Accumulators,
    sampler: vk::Sampler,
}

/// Radiance storage for one of the two structures.
pub enum RadianceStorage {
    /// For the sparse octree.
    Octree(OctreeRadiance),
    /// For the dense grid.
    Dense(DenseRadiance),
}

/// The structure radiance is stored for, with its storage.
#[derive(Clone, Copy)]
pub enum RadianceTarget<'a> {
    /// Radiance stored for an octree.
    Octree {
        /// The octree.
        octree: &'a Octree,
        /// Its radiance.
        radiance: &'a OctreeRadiance,
        /// Its directional opacity bricks ([`BrickPool::opacity`]), whose opacity packed
        /// radiance bricks are premultiplied by.
        opacity_bricks: &'a Image,
    },
    /// Radiance stored for a dense grid.
    Dense {
        /// The grid.
        voxels: &'a VoxelGrid,
        /// Its radiance.
        radiance: &'a DenseRadiance,
    },
}

impl OctreeRadiance {
    /// Storage for `octree` (after its build completed) with `faces` directions, with bricks
    /// laid out like those of `pool`, packed (colour alone, [`PACKED_RADIANCE_FORMAT`]) if
    /// `packed`: that needs six faces, since only the anisotropic faces' opacity is the opacity
    /// bricks'.
    pub fn new(gpu: &Arc<Gpu>, octree: &Octree, pool: &BrickPool, faces: u32, packed: bool) -> Result<Self> {
        if packed && faces != ANISOTROPIC_FACES {
            return Err(Error::InvalidArgument(format!(
                "packed radiance needs anisotropic radiance ({ANISOTROPIC_FACES} faces, not {faces}): the opacity it \
                 leaves out is read from the directional opacity bricks"
            )));
        }
        let format = if packed { PACKED_RADIANCE_FORMAT } else { RADIANCE_FORMAT };
        gpu.check_format_features(
            format,
            vk::FormatFeatureFlags::STORAGE_IMAGE | vk::FormatFeatureFlags::SAMPLED_IMAGE_FILTER_LINEAR,
            "radiance bricks",
        )?;
        let state = octree.read_state()?;
        let leaves = state.levels[octree.leaf_level as usize];
        let leaf_radiance = Buffer::device_array(gpu, "octree leaf radiance", u64::from(leaves.node_count) * 16)?;
        let interior = u64::from(leaves.first_node) * u64::from(faces) * 16;
        let interior_radiance = Buffer::device_array(gpu, "octree interior radiance", interior)?;
        let rgba32f = |buffer, what| TexelView::new(buffer, what, vk::Format::R32G32B32A32_SFLOAT, 16);
        let texels = [
            rgba32f(&leaf_radiance, "octree leaf radiance as texels")?,
            rgba32f(&interior_radiance, "octree interior radiance as texels")?,
        ];
        let accumulators = Accumulators::new(
            gpu,
            u64::from(leaves.node_count),
            1,
            false,
            u64::from(leaves.first_node + leaves.node_count),
        )?;
        let extent = pool.extent;
        // Bricks past the last node are never filled; filtered fetches at an edge reach them.
        let bricks = Image::zeroed_volume(
            gpu,
            "radiance bricks",
            vk::Extent3D { width: extent.width * faces, ..extent },
            format,
            "radiance brick image side in texels",
            "maxImageDimension3D of the device (the faces lie side by side)",
        )?;
        let sampler = sampler(gpu, vk::Filter::LINEAR, vk::SamplerAddressMode::CLAMP_TO_EDGE, 0.0, None)?;
        Ok(Self {
            gpu: gpu.clone(),
            faces,
            texels,
            leaf_radiance,
            interior_radiance,
            accumulators,
            bricks,
            packed,
            sampler,
        })
    }

    /// The trilinear sampler cone tracing reads it with.
    pub fn sampler(&self) -> vk::Sampler {
        self.sampler
    }

    /// GPU memory it holds.
    pub fn bytes(&self) -> u64 {
        self.leaf_radiance.size + self.interior_radiance.size + self.accumulators.bytes() + self.bricks.bytes()
    }
}

impl Drop for OctreeRadiance {
    fn drop(&mut self) {
        // SAFETY: the owner guarantees the GPU is done with the storage.
        unsafe { self.gpu.device.destroy_sampler(self.sampler, None) };
    }
}

impl DenseRadiance {
    /// Allocates radiance for the dense grid `voxels` with `faces` directions.
    pub fn new(gpu: &Arc<Gpu>, voxels: &VoxelGrid, faces: u32) -> Result<Self> {
        let n = voxels.grid.resolution;
        let usage = vk::ImageUsageFlags::STORAGE | vk::ImageUsageFlags::SAMPLED | vk::ImageUsageFlags::TRANSFER_SRC;
        let cube = vk::Extent3D { width: n, height: n, depth: n };
        let face_pyramids = FacePyramids::new(gpu, "radiance pyramid", n, RADIANCE_FORMAT, faces)?;
        let lattice = DenseLattice::new(gpu, "radiance lattice", n, RADIANCE_FORMAT, faces)?;
        let leaves = Image::new(gpu, "radiance leaves", vk::ImageType::TYPE_3D, cube, RADIANCE_FORMAT, 1, usage)?;
        let accumulators = Accumulators::new(gpu, u64::from(n).pow(3), 1, false, 0)?;
        let sampler = sampler(gpu, vk::Filter::LINEAR, vk::SamplerAddressMode::CLAMP_TO_EDGE, 0.0, None)?;
        Ok(Self { gpu: gpu.clone(), faces, leaves, face_pyramids, lattice, accumulators, sampler })
    }

    /// The trilinear sampler cone tracing reads it with.
    pub fn sampler(&self) -> vk::Sampler {
        self.sampler
    }

    /// GPU memory it holds.
    pub fn bytes(&self) -> u64 {
        self.leaves.bytes() + self.face_pyramids.bytes() + self.lattice.bytes() + self.accumulators.bytes()
    }
}

impl Drop for DenseRadiance {
    fn drop(&mut self) {
        // SAFETY: the owner guarantees the GPU is done with the storage.
        unsafe { self.gpu.device.destroy_sampler(self.sampler, None) };
    }
}

impl RadianceStorage {
    /// Injection's sums.
    pub fn accumulators(&self) -> &Accumulators {
        match self {
            RadianceStorage::Octree(r) => &r.accumulators,
            RadianceStorage::Dense(r) => &r.accumulators,
        }
    }

    /// Injection's sums, for the renderer to note what they hold.
    pub fn accumulators_mut(&mut self) -> &mut Accumulators {
        match self {
            RadianceStorage::Octree(r) => &mut r.accumulators,
            RadianceStorage::Dense(r) => &mut r.accumulators,
        }
    }

    /// Gives the sums one set of floats, or (`per_view`, the octree only) `views` sets in
    /// fixed point, none injected yet, where they are not that already; returns the sums it
    /// replaced, which earlier frames in flight may still use.
    pub fn set_accumulator_sets(&mut self, per_view: bool, views: u32) -> Result<Option<Accumulators>> {
        let (gpu, accumulators) = match self {
            RadianceStorage::Octree(r) => (&r.gpu, &mut r.accumulators),
            RadianceStorage::Dense(_) if per_view => {
                return Err(Error::InvalidArgument(
                    "injection sums kept per light view are an octree option: the dense grid's are per voxel".into(),
                ));
            }
            RadianceStorage::Dense(r) => (&r.gpu, &mut r.accumulators),
        };
        let sets = if per_view { views.max(1) } else { 1 };
        if accumulators.sets != sets || accumulators.fixed_point != per_view {
            let new = Accumulators::new(gpu, accumulators.slots, sets, per_view, accumulators.nodes)?;
            return Ok(Some(std::mem::replace(accumulators, new)));
        }
        Ok(None)
    }

    /// GPU memory it holds.
    pub fn bytes(&self) -> u64 {
        match self {
            RadianceStorage::Octree(r) => r.bytes(),
            RadianceStorage::Dense(r) => r.bytes(),
        }
    }

    /// Directions per value: 6 (anisotropic) or 1 (isotropic).
    pub fn faces(&self) -> u32 {
        match self {
            RadianceStorage::Octree(r) => r.faces,
            RadianceStorage::Dense(r) => r.faces,
        }
    }

    /// Whether the octree's radiance bricks are packed (colour alone); never for the dense grid.
    pub fn packed(&self) -> bool {
        matches!(self, RadianceStorage::Octree(r) if r.packed)
    }

    /// The image cone tracing samples ([`RADIANCE_FORMAT`], or [`PACKED_RADIANCE_FORMAT`] for
    /// packed bricks): the radiance bricks, or the dense lattice atlas.
    pub fn traced_image(&self) -> &Image {
        match self {
            RadianceStorage::Octree(r) => &r.bricks,
            RadianceStorage::Dense(r) => &r.lattice.image,
        }
    }
}

impl<'a> RadianceTarget<'a> {
    /// Injection's sums.
    pub fn accumulators(self) -> &'a Accumulators {
        match self {
            RadianceTarget::Octree { radiance, .. } => &radiance.accumulators,
            RadianceTarget::Dense { radiance, .. } => &radiance.accumulators,
        }
    }

    /// Directions per value: 6 (anisotropic) or 1 (isotropic).
    pub fn faces(self) -> u32 {
        match self {
            RadianceTarget::Octree { radiance, .. } => radiance.faces,
            RadianceTarget::Dense { radiance, .. } => radiance.faces,
        }
    }

    /// The image cone tracing samples (radiance bricks, or the dense lattice) with its sampler.
    pub fn sampled(self) -> (&'a Image, vk::Sampler) {
        match self {
            RadianceTarget::Octree { radiance, .. } => (&radiance.bricks, radiance.sampler),
            RadianceTarget::Dense { radiance, .. } => (&radiance.lattice.image, radiance.sampler),
        }
    }
}

/// The radiance filter's pipelines. Create once per device.
pub struct RadianceFilter {
    gpu: Arc<Gpu>,
    _objects: PassObjects,
    octree_layout: vk::PipelineLayout,
    dense_layout: vk::PipelineLayout,
    /// The octree's leaves, resolve and emission passes.
    octree: [vk::Pipeline; 3],
    /// The octree's mip, one pipeline per face count (a specialization constant, so that its
    /// loop over the faces unrolls) and per kind of children (leaves or not), compiled the first
    /// time it is needed.
    octree_mips: LazyPipelines<(u32, bool)>,
    /// The octree's resolve of fixed-point sums kept per light view.
    octree_resolve_fixed: vk::Pipeline,
    /// The octree's listing of the nodes an update over the changed leaves recomputes.
    octree_changed_nodes: vk::Pipeline,
    /// The brick fill's pipelines, one per face and face count (see [`BrickFace`]), compiled the
    /// first time a storage with that many faces is filtered.
    bricks: LazyPipelines<BrickFace>,
    /// The dense grid's leaves, resolve and emission passes.
    dense: [vk::Pipeline; 3],
    /// The dense grid's mip, one pipeline per face count and face (specialization constants).
    dense_mips: LazyPipelines<(u32, u32)>,
    lattice: LatticeFill,
}

/// One face of the radiance bricks of a storage with `faces` directions: the specialization
/// constants of glsl/radiance_bricks_octree.comp, whose unrolled loops need both known, and
/// whether the level below is the leaves; and whether the bricks are packed
/// (glsl/radiance_bricks_octree_packed.comp).
#[derive(Clone, Copy, PartialEq, Eq, Hash)]
struct BrickFace {
    faces: u32,
    face: u32,
    from_leaves: bool,
    packed: bool,
}

/// The steps of the filter; the first three index the pipeline arrays.
#[derive(Clone, Copy)]
enum Step {
    Leaves = 0,
    Resolve = 1,
    Emission = 2,
    Mip = 3,
    Bricks = 4,
    /// The octree's list of nodes to update (radiance_changed_octree.comp).
    ChangedNodes = 5,
}

/// Edge of the dense passes' 3D workgroups (local_size in radiance_dense.glsl).
const DENSE_GROUP_EDGE: u32 = 4;

fn level_dispatch_offset(level: u32) -> u64 {
    (std::mem::offset_of!(OctreeState, level_dispatch) + level as usize * size_of::<DispatchArgs>()) as u64
}

impl RadianceFilter {
    /// Compiles the pass's pipelines from the embedded SPIR-V.
    pub fn new(gpu: &Arc<Gpu>) -> Result<Self> {
        let compute = vk::ShaderStageFlags::COMPUTE;
        let storage = vk::DescriptorType::STORAGE_BUFFER;
        let image = vk::DescriptorType::STORAGE_IMAGE;
        let mut objects = PassObjects::new(gpu);
        // Bindings 6-8: the child words and the leaf and interior radiance as texel buffers; 9:
        // the opacity bricks, which only the packed brick fill reads.
        let texels = vk::DescriptorType::STORAGE_TEXEL_BUFFER;
        // Binding 0: the octree's state, a uniform block.
        let uniform = vk::DescriptorType::UNIFORM_BUFFER;
        let octree_set = objects.push_set_layout(&compute_bindings(
            &[&[uniform][..], &[storage; 4], &[image], &[texels; 3], &[image]].concat(),
        ))?;
        let dense_set = objects.push_set_layout(&[
            binding(0, image, 1, compute),
            binding(1, image, 1, compute),
            binding(2, image, 1, compute),
            binding(3, storage, 1, compute),
            binding(4, storage, 1, compute),
            binding(5, storage, 1, compute),
            binding(6, storage, 1, compute),
            binding(7, image, 1, compute),
            binding(8, image, 1, compute),
            binding(9, image, 1, compute),
            binding(10, vk::DescriptorType::STORAGE_TEXEL_BUFFER, 1, compute),
        ])?;
        let push = size_of::<RadiancePush>() as u32;
        let octree_layout = objects.compute_layout(&[octree_set], push)?;
        let dense_layout = objects.compute_layout(&[dense_set], push)?;
        let octree = [
            objects.compute(octree_layout, shaders::RADIANCE_LEAVES_OCTREE_COMP)?,
            objects.compute(octree_layout, shaders::RADIANCE_RESOLVE_OCTREE_COMP)?,
            objects.compute(octree_layout, shaders::RADIANCE_EMISSION_OCTREE_COMP)?,
        ];
        let octree_resolve_fixed = objects.compute(octree_layout, shaders::RADIANCE_RESOLVE_OCTREE_FIXED_COMP)?;
        let octree_changed_nodes = objects.compute(octree_layout, shaders::RADIANCE_CHANGED_OCTREE_COMP)?;
        let dense = [
            objects.compute(dense_layout, shaders::RADIANCE_LEAVES_DENSE_COMP)?,
            objects.compute(dense_layout, shaders::RADIANCE_RESOLVE_DENSE_COMP)?,
            objects.compute(dense_layout, shaders::RADIANCE_EMISSION_DENSE_COMP)?,
        ];
        Ok(Self {
            gpu: gpu.clone(),
            _objects: objects,
            octree_layout,
            dense_layout,
            octree,
            octree_mips: LazyPipelines::new(gpu),
            octree_resolve_fixed,
            octree_changed_nodes,
            bricks: LazyPipelines::new(gpu),
            dense,
            dense_mips: LazyPipelines::new(gpu),
            lattice: LatticeFill::new(gpu)?,
        })
    }

    /// The octree mip for a storage of `faces` faces, of the level above the leaves or of one
    /// above that, compiled on first use.
    fn octree_mip(&self, faces: u32, from_leaves: bool) -> Result<vk::Pipeline> {
        self.octree_mips.get((faces, from_leaves), || {
            specialized_compute_pipeline(
                &self.gpu,
                self.octree_layout,
                shaders::RADIANCE_MIP_OCTREE_COMP,
                &[faces, u32::from(from_leaves)],
            )
        })
    }

    /// The dense mip of face `face` of `faces`, compiled on first use.
    fn dense_mip(&self, faces: u32, face: u32) -> Result<vk::Pipeline> {
        self.dense_mips.get((faces, face), || {
            let spirv = shaders::RADIANCE_MIP_DENSE_COMP;
            specialized_compute_pipeline(&self.gpu, self.dense_layout, spirv, &[faces, face])
        })
    }

    /// The pipeline filling `brick_face`, compiled on first use.
    fn brick_pipeline(&self, brick_face: BrickFace) -> Result<vk::Pipeline> {
        self.bricks.get(brick_face, || {
            let constants = [brick_face.faces, brick_face.face, u32::from(brick_face.from_leaves)];
            let spirv = if brick_face.packed {
                shaders::RADIANCE_BRICKS_OCTREE_PACKED_COMP
            } else {
                shaders::RADIANCE_BRICKS_OCTREE_COMP
            };
            specialized_compute_pipeline(&self.gpu, self.octree_layout, spirv, &constants)
        })
    }

    /// Starts the leaves over: no radiance, the leaf's opacity.
    pub fn record_leaves(&self, list: &mut PassList<'_>, target: RadianceTarget<'_>, push: RadiancePush) -> Result<()> {
        self.run(list, "radiance: leaves", target, Step::Leaves, push)
    }

    /// Clears the accumulator sets `sets` before views are injected into them.
    pub fn record_clear(&self, list: &mut PassList<'_>, target: RadianceTarget<'_>, sets: Range<u32>) -> Result<()> {
        let accumulators = target.accumulators();
        let uses: Vec<Use> = accumulators.buffers().iter().map(|b| Use::buffer(b, Access::TransferWrite)).collect();
        let device = &self.gpu.device;
        if sets.is_empty() || sets.end > accumulators.sets {
            return Err(Error::InvalidArgument(format!(
                "accumulator sets {sets:?} to clear, of {} (an empty range or past the last)",
                accumulators.sets
            )));
        }
        let set_bytes = accumulators.slots * if accumulators.fixed_point { 8 } else { 4 };
        let (offset, size) = (u64::from(sets.start) * set_bytes, u64::from(sets.end - sets.start) * set_bytes);
        list.pass("radiance: clear accumulators", &uses, |cmd| {
            for buffer in accumulators.buffers() {
                // SAFETY: the buffer was created with TRANSFER_DST, and holds `accumulators.sets`
                // sets of `set_bytes` (a multiple of 4); 0 is +0.0 or integer 0 in every slot.
                unsafe { device.cmd_fill_buffer(cmd, buffer.raw, offset, size, 0) };
            }
            Ok(())
        })
    }

    /// Empties the box of changed leaves (fixed-point sums) once an update has used it.
    pub fn record_forget_changes(&self, list: &mut PassList<'_>, target: RadianceTarget<'_>) -> Result<()> {
        let Some(changed) = &target.accumulators().changed else { return Ok(()) };
        let device = &self.gpu.device;
        list.pass("radiance: forget the changed leaves", &[Use::buffer(changed, Access::TransferWrite)], |cmd| {
            // SAFETY: the buffer was created with TRANSFER_DST and holds the box.
            unsafe { forget_changes(device, cmd, changed) };
            Ok(())
        })
    }

    /// Lists, level by level, the nodes an update over the changed leaves recomputes (those
    /// whose cell, widened by one cell of their level, meets the box of changed leaves), for
    /// the passes recorded with [`RADIANCE_CHANGED_ONLY`] to dispatch over. The octree's
    /// fixed-point sums only.
    pub fn record_changed_nodes(
        &self,
        list: &mut PassList<'_>,
        target: RadianceTarget<'_>,
        push: RadiancePush,
    ) -> Result<()> {
        let Some(changed) = &target.accumulators().changed else {
            return Err(Error::InvalidArgument("only the octree's fixed-point sums list changed nodes".into()));
        };
        let device = &self.gpu.device;
        // Per level: no workgroups along x yet (the listing raises it), one along y and z, none listed.
        let cleared: Vec<u32> = (0..OCTREE_MAX_LEVELS).flat_map(|_| [0, 1, 1, 0]).collect();
        list.pass("radiance: changed nodes: reset", &[Use::buffer(changed, Access::TransferWrite)], |cmd| {
            // SAFETY: the buffer was created with TRANSFER_DST and holds the per-level words
            // from CHANGED_LEVEL_ARGS_WORD; the data is under 65536 bytes and a multiple of 4.
            unsafe {
                device.cmd_update_buffer(
                    cmd,
                    changed.raw,
                    u64::from(CHANGED_LEVEL_ARGS_WORD) * 4,
                    bytemuck::cast_slice(&cleared),
                )
            };
            Ok(())
        })?;
        let push = RadiancePush { flags: 0, ..push };
        for level in 0..=push.leaf_level {
            let push = RadiancePush { level, ..push };
            self.run(list, &format!("radiance L{level}: changed nodes"), target, Step::ChangedNodes, push)?;
        }
        Ok(())
    }

    /// Adds a light's area-weighted mean to every leaf: its sums in the `push.sum_sets`
    /// accumulator sets from `push.sum_set` (one per view of the light where they are kept per
    /// view) added up.
    pub fn record_resolve(
        &self,
        list: &mut PassList<'_>,
        name: &str,
        target: RadianceTarget<'_>,
        push: RadiancePush,
    ) -> Result<()> {
        self.run(list, name, target, Step::Resolve, push)
    }

    /// Adds every occupied leaf's emission.
    pub fn record_emission(
        &self,
        list: &mut PassList<'_>,
        target: RadianceTarget<'_>,
        push: RadiancePush,
    ) -> Result<()> {
        self.run(list, "radiance: emission", target, Step::Emission, push)
    }

    /// Filters the leaves up every level (every face), and fills the octree's radiance bricks.
    pub fn record_filter(&self, list: &mut PassList<'_>, target: RadianceTarget<'_>, push: RadiancePush) -> Result<()> {
        let push = RadiancePush { faces: target.faces(), ..push };
        for level in (0..push.leaf_level).rev() {
            let push = RadiancePush { level, ..push };
            match target {
                RadianceTarget::Octree { .. } => {
                    self.run(list, &format!("radiance L{level}: mip"), target, Step::Mip, push)?
                }
                // One dispatch per face: each face's pyramid has its own storage views.
                RadianceTarget::Dense { .. } => {
                    for face in 0..push.faces {
                        let push = RadiancePush { face, ..push };
                        self.run(list, &format!("radiance L{level}: mip face {face}"), target, Step::Mip, push)?;
                    }
                }
            }
        }
        match target {
            RadianceTarget::Octree { .. } => {
                for level in 0..push.leaf_level {
                    let push = RadiancePush { level, ..push };
                    self.run(list, &format!("radiance L{level}: bricks"), target, Step::Bricks, push)?;
                }
                Ok(())
            }
            RadianceTarget::Dense { radiance, .. } => self.lattice.record(
                list,
                LatticeSource::Radiance(&radiance.leaves),
                &radiance.face_pyramids,
                &radiance.lattice,
            ),
        }
    }

    fn run(
        &self,
        list: &mut PassList<'_>,
        name: &str,
        target: RadianceTarget<'_>,
        step: Step,
        push: RadiancePush,
    ) -> Result<()> {
        let accumulators = target.accumulators().buffers();
        let sums = accumulators.map(|b| Bound::storage_buffer(b, Access::ComputeRead));
        let push = RadiancePush { faces: target.faces(), ..push };
        let name =
            if push.flags & RADIANCE_CHANGED_ONLY != 0 { format!("{name} (changed leaves)") } else { name.into() };
        let name = name.as_str();
        match target {
            RadianceTarget::Octree { octree, radiance, opacity_bricks } => {
                let changed = target.accumulators().changed.as_ref();
                let push = RadiancePush {
                    changed_box: target.accumulators().changed_box_address()?,
                    leaf_emitted: octree.leaf_emitted_address(),
                    node_cells: octree.node_cell_address(),
                    leaf_radiance: radiance.leaf_radiance.device_address()?,
                    interior_radiance: radiance.interior_radiance.device_address()?,
                    ..push
                };
                let packed_fill = matches!(step, Step::Bricks) && radiance.packed;
                // Every binding of the set is pushed, the opacity bricks too where only the packed
                // fill reads them: a binding left unwritten leaves the driver's copy of the set
                // partly uninitialized.
                let mut bound = vec![Bound::uniform(octree.state_buffer())];
                bound.extend(sums);
                bound.extend([
                    match step {
                        Step::Bricks => Bound::storage_image(&radiance.bricks, Access::ComputeWrite),
                        _ => Bound::unread_image(&radiance.bricks),
                    },
                    Bound::texels(octree.child_word_texels(), octree.node_buffer(), Access::ComputeRead),
                    // Read through the views, written by address.
                    Bound::texels(&radiance.texels[0], &radiance.leaf_radiance, Access::ComputeWrite),
                    Bound::texels(&radiance.texels[1], &radiance.interior_radiance, Access::ComputeWrite),
                    if packed_fill {
                        Bound::storage_image(opacity_bricks, Access::ComputeRead)
                    } else {
                        Bound::unread_image(opacity_bricks)
                    },
                ]);
                let (mut uses, descriptors) = bind(&bound);
                // Not bound: the tree's cells and leaf emission (by address), its dispatch
                // arguments, and the box and lists of changed leaves.
                uses.extend(octree.read_uses());
                let listing = matches!(step, Step::ChangedNodes);
                let changed_access = if listing { Access::ComputeWrite } else { Access::ComputeRead };
                uses.extend(changed.map(|box_| Use::buffer(box_, changed_access)));
                if let Some(changed) = changed.filter(|_| push.flags & RADIANCE_CHANGED_ONLY != 0) {
                    uses.push(Use::buffer(changed, Access::IndirectArgs));
                }
                let level = if matches!(step, Step::Mip | Step::Bricks | Step::ChangedNodes) {
                    push.level
                } else {
                    push.leaf_level
                };
                // Over the level's list of nodes to update, or over all its nodes.
                let groups = match changed {
                    Some(changed) if push.flags & RADIANCE_CHANGED_ONLY != 0 => {
                        Groups::Indirect(changed, u64::from(CHANGED_LEVEL_ARGS_WORD + 4 * level) * 4)
                    }
                    _ => Groups::Indirect(octree.state_buffer(), level_dispatch_offset(level)),
                };
                // The brick fill runs once per face, each face's pipeline specialized for it; it
                // and the mip also for whether the level below is the leaves.
                let from_leaves = push.level + 1 == push.leaf_level;
                let pipelines = match step {
                    Step::Bricks => (0..push.faces)
                        .map(|face| {
                            let packed = radiance.packed;
                            self.brick_pipeline(BrickFace { faces: push.faces, face, from_leaves, packed })
                        })
                        .collect::<Result<Vec<_>>>()?,
                    Step::Resolve if target.accumulators().fixed_point => vec![self.octree_resolve_fixed],
                    Step::ChangedNodes => vec![self.octree_changed_nodes],
                    Step::Mip => vec![self.octree_mip(push.faces, from_leaves)?],
                    _ => vec![self.octree[step as usize]],
                };
                list.pass(name, &uses, |cmd| {
                    for &pipeline in &pipelines {
                        let pipeline = (pipeline, self.octree_layout);
                        dispatch(&self.gpu, cmd, pipeline, &descriptors, bytemuck::bytes_of(&push), groups);
                    }
                    Ok(())
                })
            }
            RadianceTarget::Dense { voxels, radiance } => {
                let push = RadiancePush { running_mean: u32::from(voxels.running_mean()), ..push };
                let leaves = &radiance.leaves;
                let leaf_view = [leaves.view];
                let from_leaves = push.level + 1 == push.leaf_level;
                let pyramid = &radiance.face_pyramids.images[push.face as usize];
                let (finer_view, coarser_view) = match step {
                    Step::Mip => {
                        let pyramids = &radiance.face_pyramids;
                        let finer =
                            if from_leaves { leaves.view } else { pyramids.level_view(push.face, push.level + 1) };
                        ([finer], [pyramids.level_view(push.face, push.level)])
                    }
                    _ => ([leaves.view], [leaves.view]),
                };
                // The leaves, the finer and the coarser level: a mip reads the level below (the
                // leaves, or the pyramid it writes) and writes its own; the other steps write
                // the leaves, bound in all three places.
                let [leaf_binding, finer, coarser] = match step {
                    Step::Mip if from_leaves => [
                        Bound::storage_views(leaves, &leaf_view, Access::ComputeRead),
                        Bound::storage_views(leaves, &finer_view, Access::ComputeRead),
                        Bound::storage_views(pyramid, &coarser_view, Access::ComputeWrite).discard(),
                    ],
                    Step::Mip => [
                        Bound::unread_views(&leaf_view),
                        Bound::storage_views(pyramid, &finer_view, Access::ComputeWrite),
                        Bound::storage_views(pyramid, &coarser_view, Access::ComputeWrite),
                    ],
                    _ => {
                        let written = |views| {
                            let bound = Bound::storage_views(leaves, views, Access::ComputeWrite);
                            if let Step::Leaves = step { bound.discard() } else { bound }
                        };
                        [written(&leaf_view), written(&finer_view), written(&coarser_view)]
                    }
                };
                let emission = voxels.emission_views();
                let emission = emission.bindings();
                let (emission_images, emission_sums) = emission.bound();
                let mut bound = emission_images.to_vec();
                bound.extend(sums);
                bound.extend([leaf_binding, finer, coarser, emission_sums]);
                let (uses, descriptors) = bind(&bound);
                list.pass(name, &uses, |cmd| {
                    let level = if let Step::Mip = step { push.level } else { push.leaf_level };
                    let edge = (1u32 << level).div_ceil(DENSE_GROUP_EDGE);
                    let pipeline = match step {
                        Step::Mip => self.dense_mip(push.faces, push.face)?,
                        _ => self.dense[step as usize],
                    };
                    let pipeline = (pipeline, self.dense_layout);
                    dispatch(
                        &self.gpu,
                        cmd,
                        pipeline,
                        &descriptors,
                        bytemuck::bytes_of(&push),
                        Groups::Direct([edge; 3]),
                    );
                    Ok(())
                })
            }
        }
    }
}
