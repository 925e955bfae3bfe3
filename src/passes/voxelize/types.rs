//! The voxelizer's plain types: what a grid accumulates and writes, the path triangles take, and
//! the GPU structs its shaders share.

use ash::vk;

use crate::error::{Error, Result};
use crate::gpu_constants::{
    ATTRIBUTE_ALBEDO, ATTRIBUTE_EMISSION, ATTRIBUTE_NORMAL, FRAGMENT_POSITION_BITS, MAX_COMPUTED_SIDE,
};
use crate::grid::Grid;
use crate::scene::DrawCommand;

/// Which averaged attributes to accumulate besides occupancy.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Attributes {
    /// Mean base colour.
    pub albedo: bool,
    /// Mean unit normal.
    pub normal: bool,
    /// Only allocated when the scene has emissive materials.
    pub emission: bool,
}

impl Attributes {
    /// Every attribute (emission only where the scene emits).
    pub const ALL: Attributes = Attributes { albedo: true, normal: true, emission: true };
    /// Occupancy alone.
    pub const NONE: Attributes = Attributes { albedo: false, normal: false, emission: false };

    /// The `ATTRIBUTE_*` bits the shaders test.
    pub(crate) fn flags(self) -> u32 {
        (if self.albedo { ATTRIBUTE_ALBEDO } else { 0 })
            | (if self.normal { ATTRIBUTE_NORMAL } else { 0 })
            | (if self.emission { ATTRIBUTE_EMISSION } else { 0 })
    }

    pub(super) fn any(self) -> bool {
        self.flags() != 0
    }
}

/// Uniform block of the voxelization stages; twin of `VoxelizeParams` in voxelize_common.glsl.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct VoxelizeParams {
    /// Voxels per axis.
    pub resolution: u32,
    /// Stored emission is relative to this (the brightest emitter).
    pub emission_scale: f32,
    /// Records the fragment list holds.
    pub fragment_capacity: u32,
    /// Padding to the address's alignment.
    pub pad0: u32,
    /// Device address of the fragment list (0 for dense output).
    pub fragments: u64,
    /// Device address of the dense grid's albedo and normal sums (0 where neither is summed).
    pub surface_sums: u64,
    /// Device address of its emission sums (0 where not summed).
    pub emission_sums: u64,
}

/// One covered voxel of one triangle; twin of `VoxelFragment` in voxelize_common.glsl. The
/// words of attributes the grid does not accumulate ([`VoxelGrid::attributes`](super::VoxelGrid::attributes)) are left
/// unwritten and hold whatever the list's memory held.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct VoxelFragment {
    /// x | y << 10 | z << 20.
    pub position: u32,
    /// RGBA8 unorm, alpha 1.
    pub albedo: u32,
    /// RGB8 unorm of n * 0.5 + 0.5.
    pub normal: u32,
    /// RGB8 unorm of emission / emission_scale.
    pub emission: u32,
}

impl VoxelFragment {
    /// The fragment's voxel, unpacked from 10 bits per axis.
    pub fn voxel(&self) -> [u32; 3] {
        let mask = (1 << FRAGMENT_POSITION_BITS) - 1;
        [0, 1, 2].map(|axis| (self.position >> (axis * FRAGMENT_POSITION_BITS)) & mask)
    }
}

/// What a voxelization writes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum VoxelOutput {
    /// Occupancy and a fragment count image covering the whole grid, and the exact sums of each
    /// accumulated attribute's quantized channels, three 32-bit words a voxel, albedo and
    /// normal side by side in one record (40 bytes per voxel with all three attributes).
    Dense,
    /// Occupancy and one packed RGBA8 word per attribute and voxel (12 bytes with all three):
    /// the mean kept by a bounded compare-and-swap loop, count in alpha, saturating at
    /// `RUNNING_MEAN_COUNT_LIMIT` contributions. Every update rounds the mean to 8 bits, so it
    /// drifts from the exact mean and stops moving once a contribution's share falls below half
    /// a step (see glsl/voxelize.frag).
    DenseRunningMean,
    /// One [`VoxelFragment`] per covered voxel and triangle, for the sparse octree; holds at most
    /// `capacity` records (the statistics still count the rest, so overflow is detected).
    FragmentList {
        /// Records the list holds.
        capacity: u32,
    },
}

/// Per-draw push constants; twin of `VoxelizePush` in voxelize_common.glsl.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct VoxelizePush {
    /// Model space to grid units, composed in f64: the rows of the affine matrix (its last
    /// row is always 0, 0, 0, 1).
    pub model_to_grid: [[f32; 4]; 3],
    /// The inverse transpose of the model's world matrix (columns).
    pub normal_to_world: [[f32; 4]; 3],
    /// Index into the material buffer.
    pub material_index: u32,
    /// Compute and split passes: the first index of the draw (or of its unit).
    pub first_index: u32,
    /// Compute and split passes: the triangles of the draw (or of its unit).
    pub triangle_count: u32,
    /// Compute path: added to every index of the draw.
    pub vertex_offset: i32,
    /// Hybrid split pass: triangles whose projected box is wider than this many columns are
    /// the geometry shader's, the others compute's.
    pub split_side: u32,
    /// Hybrid split pass: of compute's triangles, those wider than this many columns are shared
    /// among [`SHARED_LANES`](crate::gpu_constants::SHARED_LANES) invocations.
    pub shared_side: u32,
    /// Hybrid split and shared passes: device address of the unit recorded (a [`SplitUnit`](crate::passes::triangle_split::SplitUnit)).
    pub split_unit: u64,
}

impl VoxelizePush {
    /// The constants every pass takes from a draw: its transform into `grid`, its normal
    /// transform, material and vertex offset.
    pub(super) fn for_draw(grid: &Grid, draw: &DrawCommand) -> Result<Self> {
        Ok(Self {
            model_to_grid: affine_rows(grid.model_to_grid(draw.transform))?,
            normal_to_world: draw.normal_to_world,
            material_index: draw.material,
            vertex_offset: draw.vertex_offset,
            ..Default::default()
        })
    }
}

/// The rows of the affine `model_to_grid`, as [`VoxelizePush`] takes them; an error for a
/// projective matrix, which no glTF node produces.
pub(super) fn affine_rows(model_to_grid: glam::Mat4) -> Result<[[f32; 4]; 3]> {
    let rows = model_to_grid.transpose();
    if rows.w_axis != glam::Vec4::W {
        return Err(Error::InvalidArgument(format!("a draw's transform is not affine (last row {})", rows.w_axis)));
    }
    Ok([rows.x_axis.to_array(), rows.y_axis.to_array(), rows.z_axis.to_array()])
}

const _: () = assert!(size_of::<VoxelizePush>() <= 128, "Vulkan guarantees only 128 bytes of push constants");

/// Attributes a dense grid may average: albedo, normal, emission.
pub(super) const ATTRIBUTES: usize = 3;
pub(super) const STAGES: vk::ShaderStageFlags = vk::ShaderStageFlags::from_raw(
    vk::ShaderStageFlags::VERTEX.as_raw()
        | vk::ShaderStageFlags::GEOMETRY.as_raw()
        | vk::ShaderStageFlags::FRAGMENT.as_raw(),
);

/// How triangles reach the voxels; every path applies the same exact tests and writes the same
/// values (glsl/voxelize_surface.glsl). The default is the fastest measured: the hybrid split.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum VoxelPath {
    /// The rasteriser: the geometry shader picks each triangle's dominant axis and enlarges it,
    /// one fragment per pixel column it may touch. The reference implementation.
    GeometryShader,
    /// Triangle-parallel compute: one invocation per triangle and 8 x 8 tile of the pixel
    /// columns of its projected box. Cheap for small triangles; a draw with large ones runs
    /// every triangle with as many tiles.
    Compute,
    /// Both, split by each triangle's projected size: a GPU compute pass lists the triangles
    /// whose projected box is wider than `split_side` columns for an indirect draw through the
    /// rasteriser and those wider than `shared_side` (but not `split_side`) for an indirect
    /// dispatch of [`SHARED_LANES`](crate::gpu_constants::SHARED_LANES) compute invocations
    /// each, and voxelizes the others itself, one invocation each ([`TriangleSplit`](crate::passes::triangle_split::TriangleSplit), allocated
    /// with the grid's first hybrid voxelization).
    Hybrid {
        /// Wider triangles are rasterised, in pixel columns (1 to [`MAX_COMPUTED_SIDE`]).
        split_side: u32,
        /// Wider triangles, up to `split_side`, are shared among lanes; at `split_side` or
        /// above, none are.
        shared_side: u32,
    },
}

impl VoxelPath {
    /// The default split for [`VoxelPath::Hybrid`]: with the default shared side, the fastest
    /// on average for Sponza at 256³ and 512³ on lavapipe of the sides swept (16, 32, 48, 64
    /// columns, with shared sides of 2 to 6; those from 32 and 3 up lie within the noise).
    pub const DEFAULT_SPLIT_SIDE: u32 = 48;
    /// The default shared side for [`VoxelPath::Hybrid`], found with
    /// [`VoxelPath::DEFAULT_SPLIT_SIDE`].
    pub const DEFAULT_SHARED_SIDE: u32 = 4;
}

impl Default for VoxelPath {
    fn default() -> Self {
        VoxelPath::Hybrid { split_side: VoxelPath::DEFAULT_SPLIT_SIDE, shared_side: VoxelPath::DEFAULT_SHARED_SIDE }
    }
}

/// The sides of a validated hybrid split.
#[derive(Clone, Copy, Debug)]
pub(super) struct SplitSides {
    pub(super) split: u32,
    pub(super) shared: u32,
}

impl SplitSides {
    pub(super) fn new(split: u32, shared: u32) -> Result<Self> {
        if !(1..=MAX_COMPUTED_SIDE).contains(&split) {
            return Err(Error::InvalidArgument(format!(
                "the hybrid split side is {split} columns; it must be at least 1 and at most {MAX_COMPUTED_SIDE} \
                 (the widest triangle its compute passes walk without tiles; VoxelPath::Compute takes any)"
            )));
        }
        Ok(Self { split, shared })
    }

    /// Whether some triangles can be shared.
    pub(super) fn shares(self) -> bool {
        self.shared < self.split
    }
}
