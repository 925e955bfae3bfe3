//! Radiance storage: the injection sums, the octree's leaf and interior radiance with its
//! bricks, the dense grid's leaves, pyramids and lattice, and the target a pass works on.

use std::sync::Arc;

use ash::vk;
use gpu_allocator::MemoryLocation;

use crate::error::{Error, Result};
use crate::gpu_constants::CHANGED_NODES_WORD;
use crate::gpu_constants::OPACITY_FACES;
#[cfg(doc)]
use crate::gpu_constants::{INJECT_MARK_CHANGED, INJECT_TAKE_BACK};
use crate::passes::bricks::BrickPool;
use crate::passes::dense_mips::{DenseLattice, FacePyramids, GridEdge};
use crate::passes::octree::Octree;
use crate::passes::voxelize::VoxelGrid;
use crate::vk::pipeline::sampler;
use crate::vk::{Buffer, Gpu, Image, TexelView};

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

pub use crate::gpu_constants::LOBED_FACES;

/// Bytes of one injection sum: a 64-bit fixed-point integer.
pub const SUM_BYTES: u64 = 8;

/// Per-slot sums of injected radiance (times area weight) and of the weights, in `sets` sets of
/// `slots` each: one set that every light's views add to in turn (cleared before each light),
/// or one set per light view, kept between updates: only the views whose maps changed are
/// injected again, and where a view was drawn again in part, only that part's old contributions
/// are taken back out and its new ones added. The sums are 64-bit fixed point
/// (`SUM_BYTES` each), whose totals do not depend on the order the atomics add in, so a frame
/// is the same to the bit on every run and a contribution taken back out leaves exactly what
/// was there.
pub struct Accumulators {
    /// Σ weight × red.
    pub red: Buffer,
    /// Σ weight × green.
    pub green: Buffer,
    /// Σ weight × blue.
    pub blue: Buffer,
    /// Σ weight.
    pub weight: Buffer,
    /// Σ weight × lit-side lobe, three per slot, where the storage keeps lobes (`lobes`; one
    /// element otherwise, which the passes bind but never touch).
    pub lobe: Buffer,
    /// Whether `lobe` holds sums.
    pub lobes: bool,
    /// Slots per set (a leaf or voxel each).
    pub slots: u64,
    /// Sets of `slots`.
    pub sets: u32,
    /// The octree's nodes (0 for the dense grid).
    pub nodes: u64,
    /// Per set kept per view, the revision of the view's maps it was injected from (0: none);
    /// the renderer keeps it.
    pub injected: Vec<u64>,
    /// With sums kept per view (the octree's): the box of the leaves whose sums changed since the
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
pub(super) unsafe fn forget_changes(device: &ash::Device, cmd: vk::CommandBuffer, changed: &Buffer) {
    // SAFETY: as the caller guarantees.
    unsafe {
        device.cmd_fill_buffer(cmd, changed.raw, 0, 12, NO_CHANGED_LEAVES[0]);
        device.cmd_fill_buffer(cmd, changed.raw, 12, 12, NO_CHANGED_LEAVES[3]);
    }
}

impl Accumulators {
    /// `kept_per_view`: the sets are the light views' (with the box of changed leaves).
    /// `nodes`: the octree's node count, which the lists of changed nodes take (0 for the dense
    /// grid, whose sums are never kept per view).
    /// `lobes`: also sum lit-side lobes.
    fn new(gpu: &Arc<Gpu>, (slots, sets): (u64, u32), kept_per_view: bool, nodes: u64, lobes: bool) -> Result<Self> {
        let bytes = slots.max(1) * u64::from(sets.max(1)) * SUM_BYTES;
        gpu.check_storage_range("radiance accumulator in bytes", bytes)?;
        let lobe_bytes = if lobes { 3 * bytes } else { SUM_BYTES };
        gpu.check_storage_range("lit-side lobe sums in bytes", lobe_bytes)?;
        let usage = vk::BufferUsageFlags::STORAGE_BUFFER | vk::BufferUsageFlags::TRANSFER_DST;
        let sized = |name: &str, bytes| Buffer::new(gpu, name, bytes, usage, MemoryLocation::GpuOnly);
        let buffer = |name: &str| sized(name, bytes);
        Ok(Self {
            red: buffer("radiance sum red")?,
            green: buffer("radiance sum green")?,
            blue: buffer("radiance sum blue")?,
            weight: buffer("radiance weight")?,
            lobe: sized("lit-side lobe sums", lobe_bytes)?,
            lobes,
            slots: slots.max(1),
            sets: sets.max(1),
            injected: vec![0; sets.max(1) as usize],
            nodes,
            changed: kept_per_view.then(|| changed_leaves(gpu, nodes)).transpose()?,
        })
    }

    /// Red, green, blue and weight, in binding order (the lobe sums are bound apart, after
    /// each pass's other bindings).
    pub fn buffers(&self) -> [&Buffer; 4] {
        [&self.red, &self.green, &self.blue, &self.weight]
    }

    /// The sums every buffer holds: [`Accumulators::buffers`] and the lobe sums.
    fn all_buffers(&self) -> [&Buffer; 5] {
        [&self.red, &self.green, &self.blue, &self.weight, &self.lobe]
    }

    /// The address of [`Accumulators::changed`] for [`RadiancePush::changed_box`](crate::passes::radiance_push::RadiancePush::changed_box), 0 without it.
    pub fn changed_box_address(&self) -> Result<u64> {
        self.changed.as_ref().map_or(Ok(0), Buffer::device_address)
    }

    /// GPU memory they hold, with the changed leaves and nodes.
    pub fn bytes(&self) -> u64 {
        self.all_buffers().iter().map(|b| b.size).sum::<u64>() + self.changed.as_ref().map_or(0, |b| b.size)
    }
}

/// The octree's radiance: an RGBA32F value per leaf, `faces` per interior node, and a brick per
/// interior node and face (faces side by side along x).
pub struct OctreeRadiance {
    gpu: Arc<Gpu>,
    /// Values per interior node and brick: 6 (anisotropic), 7 (anisotropic with lit-side lobes)
    /// or 1 (isotropic).
    pub faces: u32,
    /// The leaf and interior radiance as texel buffers, which the mip and the brick fill read
    /// (see radiance_octree.glsl); dropped before the arrays they view.
    pub(super) texels: [TexelView; 2],
    /// Premultiplied radiance and opacity per leaf.
    pub leaf_radiance: Buffer,
    /// Per leaf its lit-side lobe (xyz; see `lobe_share` in glsl/opacity.glsl), where it keeps
    /// them ([`OctreeRadiance::lit_side_lobes`]); one placeholder value otherwise.
    pub leaf_lobes: Buffer,
    /// `faces` values per interior node.
    pub interior_radiance: Buffer,
    /// Injection's sums before the resolve.
    pub accumulators: Accumulators,
    /// What cone tracing samples: a brick per interior node and face, [`RADIANCE_FORMAT`] or
    /// (when `packed`) [`PACKED_RADIANCE_FORMAT`].
    pub bricks: Image,
    /// The bricks hold colour alone; the opacity comes from the octree's opacity bricks.
    pub packed: bool,
    /// Where light bounces between the voxels: each leaf's direct light, which every bounce
    /// adds its gathered light to ([`crate::passes::bounce`]).
    pub direct: Option<Box<DirectLight>>,
    sampler: vk::Sampler,
}

/// The leaves' direct light (injected and emitted), kept while bounces rewrite their radiance:
/// a copy of the leaf radiance and, where the storage keeps them, of the lit-side lobes.
pub struct DirectLight {
    /// Premultiplied radiance and opacity per leaf.
    pub radiance: Buffer,
    /// Per leaf its lit-side lobe, where the storage keeps lobes; one placeholder value otherwise.
    pub lobes: Buffer,
}

/// The dense grid's radiance: an RGBA16F image of the leaves, per face a pyramid of cell values
/// from level leaf_level - 1 up, and their lattice atlas.
pub struct DenseRadiance {
    gpu: Arc<Gpu>,
    /// Values per voxel of a level: 6 (anisotropic), 7 (with lit-side lobes) or 1 (isotropic).
    pub faces: u32,
    /// Radiance of every leaf voxel.
    pub leaves: Image,
    /// Every leaf voxel's lit-side lobe (RGBA16F, xyz), where `faces` is [`LOBED_FACES`].
    pub lobes: Option<Image>,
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

/// Radiance keeps 1 (isotropic), [`ANISOTROPIC_FACES`] or [`LOBED_FACES`] values per cell.
fn check_faces(faces: u32) -> Result<()> {
    if [1, ANISOTROPIC_FACES, LOBED_FACES].contains(&faces) {
        return Ok(());
    }
    Err(Error::InvalidArgument(format!("radiance has 1, {ANISOTROPIC_FACES} or {LOBED_FACES} faces, not {faces}")))
}

impl OctreeRadiance {
    /// Storage for `octree` (after its build completed) with `faces` directions, with bricks
    /// laid out like those of `pool`, packed (colour alone, [`PACKED_RADIANCE_FORMAT`]) if
    /// `packed`: that needs six faces, since only the anisotropic faces' opacity is the opacity
    /// bricks'. [`LOBED_FACES`] keeps lit-side lobes: a lobe per leaf and, after the six faces,
    /// a lobe face per interior node and brick. With `bounces`, the leaves' direct light is kept
    /// apart too ([`OctreeRadiance::direct`]).
    pub fn new(
        gpu: &Arc<Gpu>,
        octree: &Octree,
        pool: &BrickPool,
        faces: u32,
        (packed, bounces): (bool, bool),
    ) -> Result<Self> {
        if packed && faces != ANISOTROPIC_FACES {
            return Err(Error::InvalidArgument(format!(
                "packed radiance needs anisotropic radiance ({ANISOTROPIC_FACES} faces, not {faces}) without lobes: \
                 the opacity it leaves out is read from the directional opacity bricks, and its format holds no \
                 signed lobe"
            )));
        }
        check_faces(faces)?;
        let lit_side_lobes = faces == LOBED_FACES;
        let format = if packed { PACKED_RADIANCE_FORMAT } else { RADIANCE_FORMAT };
        gpu.check_format_features(
            format,
            vk::FormatFeatureFlags::STORAGE_IMAGE | vk::FormatFeatureFlags::SAMPLED_IMAGE_FILTER_LINEAR,
            "radiance bricks",
        )?;
        let state = octree.read_state()?;
        let leaves = state.levels[octree.leaf_level as usize];
        let leaf_radiance = Buffer::device_array(gpu, "octree leaf radiance", u64::from(leaves.node_count) * 16)?;
        let lobe_leaves = if lit_side_lobes { u64::from(leaves.node_count) } else { 1 };
        let leaf_lobes = Buffer::device_array(gpu, "octree leaf lobes", lobe_leaves * 16)?;
        let direct = bounces
            .then(|| -> Result<Box<DirectLight>> {
                Ok(Box::new(DirectLight {
                    radiance: Buffer::device_array(gpu, "octree leaf direct light", leaf_radiance.size)?,
                    lobes: Buffer::device_array(gpu, "octree leaf direct lobes", leaf_lobes.size)?,
                }))
            })
            .transpose()?;
        let interior = u64::from(leaves.first_node) * u64::from(faces) * 16;
        let interior_radiance = Buffer::device_array(gpu, "octree interior radiance", interior)?;
        let rgba32f = |buffer, what| TexelView::new(buffer, what, vk::Format::R32G32B32A32_SFLOAT, 16);
        let texels = [
            rgba32f(&leaf_radiance, "octree leaf radiance as texels")?,
            rgba32f(&interior_radiance, "octree interior radiance as texels")?,
        ];
        let accumulators = Accumulators::new(
            gpu,
            (u64::from(leaves.node_count), 1),
            false,
            u64::from(leaves.first_node + leaves.node_count),
            lit_side_lobes,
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
            leaf_lobes,
            interior_radiance,
            accumulators,
            bricks,
            packed,
            direct,
            sampler,
        })
    }

    /// Whether it keeps lit-side lobes (`faces` is [`LOBED_FACES`]).
    pub fn lit_side_lobes(&self) -> bool {
        self.faces == LOBED_FACES
    }

    /// The trilinear sampler cone tracing reads it with.
    pub fn sampler(&self) -> vk::Sampler {
        self.sampler
    }

    /// GPU memory it holds.
    pub fn bytes(&self) -> u64 {
        self.leaf_radiance.size
            + self.leaf_lobes.size
            + self.direct.as_ref().map_or(0, |d| d.radiance.size + d.lobes.size)
            + self.interior_radiance.size
            + self.accumulators.bytes()
            + self.bricks.bytes()
    }
}

impl Drop for OctreeRadiance {
    fn drop(&mut self) {
        // SAFETY: the owner guarantees the GPU is done with the storage.
        unsafe { self.gpu.device.destroy_sampler(self.sampler, None) };
    }
}

impl DenseRadiance {
    /// Allocates radiance for the dense grid `voxels` with `faces` values per voxel (1, 6, or
    /// [`LOBED_FACES`]: with lit-side lobes), beyond whose boundary lies `edge`.
    pub fn new(gpu: &Arc<Gpu>, voxels: &VoxelGrid, faces: u32, edge: GridEdge) -> Result<Self> {
        check_faces(faces)?;
        let n = voxels.grid.resolution;
        let usage = vk::ImageUsageFlags::STORAGE | vk::ImageUsageFlags::SAMPLED | vk::ImageUsageFlags::TRANSFER_SRC;
        let cube = vk::Extent3D { width: n, height: n, depth: n };
        let face_pyramids = FacePyramids::new(gpu, "radiance pyramid", n, RADIANCE_FORMAT, faces)?;
        let lattice = DenseLattice::new(gpu, "radiance lattice", n, RADIANCE_FORMAT, faces, edge)?;
        let image = |name| Image::new(gpu, name, vk::ImageType::TYPE_3D, cube, RADIANCE_FORMAT, 1, usage);
        let leaves = image("radiance leaves")?;
        let lobed = faces == LOBED_FACES;
        let lobes = lobed.then(|| image("radiance lobes")).transpose()?;
        let accumulators = Accumulators::new(gpu, (u64::from(n).pow(3), 1), false, 0, lobed)?;
        let sampler = sampler(gpu, vk::Filter::LINEAR, vk::SamplerAddressMode::CLAMP_TO_EDGE, 0.0, None)?;
        Ok(Self { gpu: gpu.clone(), faces, leaves, lobes, face_pyramids, lattice, accumulators, sampler })
    }

    /// The trilinear sampler cone tracing reads it with.
    pub fn sampler(&self) -> vk::Sampler {
        self.sampler
    }

    /// GPU memory it holds.
    pub fn bytes(&self) -> u64 {
        self.leaves.bytes()
            + self.lobes.as_ref().map_or(0, Image::bytes)
            + self.face_pyramids.bytes()
            + self.lattice.bytes()
            + self.accumulators.bytes()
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

    /// Gives the sums one set, or (`per_view`, the octree only) `views` sets, none injected
    /// yet, where they are not that already; returns the sums it replaced, which earlier frames
    /// in flight may still use.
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
        if accumulators.sets != sets || accumulators.changed.is_some() != per_view {
            let lobes = accumulators.lobes;
            let new = Accumulators::new(gpu, (accumulators.slots, sets), per_view, accumulators.nodes, lobes)?;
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

    /// Values per node: 6 (anisotropic), 7 (with lit-side lobes) or 1 (isotropic).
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

    /// Whether it keeps the leaves' direct light apart for bounces; never for the dense grid.
    pub fn keeps_direct(&self) -> bool {
        matches!(self, RadianceStorage::Octree(r) if r.direct.is_some())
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

    /// Values per node: 6 (anisotropic), 7 (with lit-side lobes) or 1 (isotropic).
    pub fn faces(self) -> u32 {
        match self {
            RadianceTarget::Octree { radiance, .. } => radiance.faces,
            RadianceTarget::Dense { radiance, .. } => radiance.faces,
        }
    }

    /// Whether it keeps lit-side lobes.
    pub fn lit_side_lobes(self) -> bool {
        self.faces() == LOBED_FACES
    }

    /// The image cone tracing samples (radiance bricks, or the dense lattice) with its sampler.
    pub fn sampled(self) -> (&'a Image, vk::Sampler) {
        match self {
            RadianceTarget::Octree { radiance, .. } => (&radiance.bricks, radiance.sampler),
            RadianceTarget::Dense { radiance, .. } => (&radiance.lattice.image, radiance.sampler),
        }
    }
}
