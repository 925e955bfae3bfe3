//! Voxelization: a scene's triangles into the voxels they cover, exactly, through one of three
//! paths that give the same voxels word for word ([`VoxelPath`]).
//!
//! # The rasterizer path (`glsl/voxelize.{vert,geom,frag}`)
//!
//! 1. **Vertex**: positions to grid units (voxel `(i, j, k)` spans `[i, i+1]³`), one f32 matrix
//!    per draw composed in f64 ([`Grid::model_to_grid`]).
//! 2. **Geometry**: the triangle's geometric normal picks the dominant axis (largest `|n|`
//!    component, ties to the lower axis; zero-area and non-finite triangles are dropped and
//!    counted). The triangle is projected onto that grid plane and each edge pushed out by the
//!    pixel square's support (plus 1/64 px for the rasterizer's snapping), so every pixel whose
//!    square touches the triangle gets a fragment. Where the offset edges meet ill-conditioned
//!    (sharp slivers) the triangle's bounding box is rasterized instead, and counted.
//! 3. **Fragment**: discards pixels outside the triangle's 2D box and pixels only the
//!    enlargement reaches, then walks the voxels of its column that the plane's depth range over
//!    the pixel spans (at most 4; `MAX_COLUMN_VOXELS` = 5 with rounding headroom) and runs the
//!    rest of the exact overlap test on each (Schwarz & Seidel's form of the triangle/box test).
//!    Thin mode uses the cube's inscribed octahedron and diamonds instead (the 6-separating
//!    criterion), about one voxel per covered pixel.
//!
//! **Why it is exact**: the enlarged triangle reaches every column the triangle's 2D projection
//! touches, the depth range over a pixel bounds every voxel the plane crosses in that column,
//! and the per-voxel test is the full separating-axis test, evaluated with `precise` grid
//! positions. So the voxel set equals an f64 reference voxelizer's up to ties (voxels within
//! rounding of the separating boundary): `tests/voxelize_exact.rs`.
//!
//! # Attributes
//!
//! Occupancy is one bit per voxel (32 along x per `r32ui` word) set with `imageAtomicOr`; an
//! x-dominant column's bits share one or two words and are set with one OR per word. A
//! contribution first claims a slot in the voxel's count with a compare-and-swap loop bounded
//! by `MAX_CAS_ATTEMPTS`; the count saturates at `COUNT_LIMIT` (2²⁴ − 1) instead of wrapping,
//! and contributions dropped at either bound are counted in [`VoxelizeStats`]. Only a claimed
//! contribution adds its 8-bit quantized albedo, normal and emission to 32-bit sums, which
//! cannot overflow below the count limit, so the mean `sum / count` is exact for any number of
//! fragments (a running mean kept in 8 bits, as usually published, re-rounds at every update and
//! its 8-bit count wraps at 255). Only the contribution that takes the count from 0 sets the
//! occupancy bit.
//!
//! The dense sums are records in a buffer, one per voxel: albedo and normal side by side (six
//! words), emission in a buffer of its own (only its passes read it). Two neighbouring sums that
//! share an aligned 64-bit word are added by one 64-bit atomic (neither carries into the other
//! below the count limit): albedo with normal take three adds, an attribute alone two (an even
//! voxel pairs red with green, an odd one green with blue). Readers load the records through an
//! RGBA32UI texel view (`glsl/dense_sums.glsl`), so a dense grid with albedo and normals is
//! bounded by `maxTexelBufferElements` (refused by name beyond). Emission is stored relative to
//! the scene's brightest emitter; alpha-masked texels produce no voxel. One 21-bit sum per
//! 64-bit word (one add per attribute) was rejected: it caps a voxel at 8,224 contributions.
//!
//! [`VoxelOutput::DenseRunningMean`] is the published packed scheme made correct: one `r32ui`
//! word per attribute (RGB8, count in the top byte), a bounded CAS loop storing
//! round(255 · (mean · count + value) / (count + 1)), and a count that stops at
//! `RUNNING_MEAN_COUNT_LIMIT` = 255 (later contributions dropped and counted) instead of wrapping
//! into the colour: 4 bytes per attribute instead of 16.
//!
//! [`VoxelOutput::FragmentList`] appends one 16-byte record per covered voxel and triangle
//! (10-bit x, y, z; RGBA8 albedo, normal and emission, only the attributes asked for), the input
//! of the octree build ([`crate::passes::octree`]). Its counter keeps counting past the
//! capacity, so the host sees an overflow and re-runs with exactly the counted size.
//!
//! Memory: occupancy takes N³/8 bytes; each enabled attribute 12 bytes a voxel plus 4 for the
//! count (exact sums) or 4 bytes (running mean). Attributes not asked for, and emission for
//! scenes without emitters, get no memory and no work.
//!
//! # The compute and hybrid paths (`glsl/voxelize.comp`, [`crate::passes::triangle_split`])
//!
//! The same triangle setup (`setup_triangle` in `glsl/voxelize_common.glsl`) and the same
//! per-column tests and writes (`voxelize_column` in `glsl/voxelize_surface.glsl`, which the
//! fragment shader calls too), with a loop instead of the rasterizer: one invocation per triangle
//! and tile of 8 × 8 pixel columns of its projected box (`VOXELIZE_TILE`). Tiles rather than one
//! invocation per triangle because llvmpipe ends a shader's loops after 65,535 iterations in all.
//! The compute passes read vertices and indices through storage texel buffer views
//! (`glsl/voxelize_vertices.glsl`).
//!
//! The hybrid path (the default) starts with a split pass: one invocation per triangle sorts it
//! by the widest side of its projected box. Wider than the split side (default 48 columns) goes
//! to the rasterizer; wider than the shared side (default 4) is *shared*, voxelized by
//! `SHARED_LANES` = 8 consecutive invocations (`glsl/voxelize_shared.comp`), each taking every
//! eighth column; the rest is *small*, voxelized on the spot by the split pass itself. Each
//! subgroup compacts its listed triangles with a ballot prefix sum and reserves its part of each
//! list with one atomic add; the reservations are the indirect draw and dispatch commands, so
//! the counts never return to the host. Every side classifies with the same `precise` grid
//! positions, so each triangle goes exactly one way. A computed triangle is at most
//! `MAX_COMPUTED_SIDE` = 64 columns wide (below llvmpipe's loop cap), so a larger split is
//! refused with that limit named. The default sides were the fastest of a sweep on lavapipe;
//! the rasterizer costs about twice as much per column of a mid-sized triangle as the shared
//! walk, and for small triangles it is the other way round.
//!
//! Every compute walk first marks, 32 columns at a time, the columns the triangle touches (the
//! cheap depth-independent test) and runs the depth loop, texture samples and writes on the
//! marked ones only (`voxelize_columns`); a column's covered voxels are gathered as a bit mask,
//! so a fragment list is reserved once per column. The draw's material is loaded once per
//! triangle. A box index becomes row and column by one f32 multiply by the box's inverse width,
//! exact below `WALK_INDEX_LIMIT` (2²²).
//!
//! # Pipelines specialized for the grid
//!
//! The mode, the attribute flags and the output are specialization constants (`VOXELIZE_MODE`,
//! `VOXELIZE_ATTRIBUTES`, `VOXELIZE_OUTPUT`), and [`Voxelizer`] compiles each of its four
//! pipelines (rasterize, compute, split, shared) for a combination the first time a grid needs
//! it: a column runs only its grid's code instead of every output's under a lane mask.

use std::sync::{Arc, OnceLock};

use ash::vk;
use gpu_allocator::MemoryLocation;

use crate::error::{Error, Result};
use crate::gpu_constants::{
    ATTRIBUTE_ALBEDO, ATTRIBUTE_EMISSION, ATTRIBUTE_NORMAL, FRAGMENT_POSITION_BITS, MAX_COMPUTED_SIDE,
    MODE_CONSERVATIVE, MODE_THIN, OCCUPANCY_BITS_PER_WORD, OUTPUT_DENSE, OUTPUT_DENSE_RUNNING_MEAN, OUTPUT_FRAGMENTS,
    VOXELIZE_GROUP_SIZE, VOXELIZE_TILE,
};
use crate::grid::Grid;
use crate::passes::triangle_split::{SplitCounts, SplitUnit, TriangleSplit, dispatch_units};
use crate::scene::{DrawCommand, GpuScene, VertexInput};
use crate::shaders;
use crate::vk::pipeline::{
    LazyPipelines, RasterTargets, allocate_sets, binding, descriptor_pool, descriptor_set_layout, pipeline_layout,
    raster_pipeline, specialized_compute_pipeline,
};
use crate::vk::{Access, Buffer, Gpu, Image, PassList, TexelView, Use};
use crate::voxels::VoxelData;
pub use crate::voxels::{VoxelMode, VoxelizeStats};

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

    fn any(self) -> bool {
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

/// What a grid's pipelines are specialized for: the specialization constants of every
/// voxelization shader (`VOXELIZE_MODE`, `VOXELIZE_ATTRIBUTES`, `VOXELIZE_OUTPUT` in
/// glsl/voxelize_common.glsl). llvmpipe runs both sides of every branch, so tested at run time
/// these cost every column the code of every output; as constants, the compiler keeps only the
/// grid's own.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
struct Specialization {
    /// `MODE_CONSERVATIVE` or `MODE_THIN`.
    mode: u32,
    /// `ATTRIBUTE_*` bits.
    attribute_flags: u32,
    /// `OUTPUT_*`.
    output_kind: u32,
}

impl Specialization {
    fn of(grid: &VoxelGrid) -> Self {
        Self {
            mode: match grid.mode {
                VoxelMode::Conservative => MODE_CONSERVATIVE,
                VoxelMode::Thin => MODE_THIN,
            },
            attribute_flags: grid.attributes.flags(),
            output_kind: match grid.output {
                VoxelOutput::Dense => OUTPUT_DENSE,
                VoxelOutput::DenseRunningMean => OUTPUT_DENSE_RUNNING_MEAN,
                VoxelOutput::FragmentList { .. } => OUTPUT_FRAGMENTS,
            },
        }
    }

    /// Constants 0, 1, 2 in the shaders' order.
    fn constants(self) -> [u32; 3] {
        [self.mode, self.attribute_flags, self.output_kind]
    }
}

/// The voxelization shaders, each compiled per [`Specialization`] the first time a grid needs
/// it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
enum Shader {
    /// The geometry-shader path (glsl/voxelize.{vert,geom,frag}).
    Raster,
    /// glsl/voxelize.comp.
    Compute,
    /// glsl/voxelize_shared.comp.
    Shared,
    /// glsl/triangle_split.comp.
    Split,
}

/// One covered voxel of one triangle; twin of `VoxelFragment` in voxelize_common.glsl. The
/// words of attributes the grid does not accumulate ([`VoxelGrid::attributes`]) are left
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
    /// Hybrid split and shared passes: device address of the unit recorded (a [`SplitUnit`]).
    pub split_unit: u64,
}

impl VoxelizePush {
    /// The constants every pass takes from a draw: its transform into `grid`, its normal
    /// transform, material and vertex offset.
    fn for_draw(grid: &Grid, draw: &DrawCommand) -> Result<Self> {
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
fn affine_rows(model_to_grid: glam::Mat4) -> Result<[[f32; 4]; 3]> {
    let rows = model_to_grid.transpose();
    if rows.w_axis != glam::Vec4::W {
        return Err(Error::InvalidArgument(format!("a draw's transform is not affine (last row {})", rows.w_axis)));
    }
    Ok([rows.x_axis.to_array(), rows.y_axis.to_array(), rows.z_axis.to_array()])
}

const _: () = assert!(size_of::<VoxelizePush>() <= 128, "Vulkan guarantees only 128 bytes of push constants");

/// Attributes a dense grid may average: albedo, normal, emission.
const ATTRIBUTES: usize = 3;
const STAGES: vk::ShaderStageFlags = vk::ShaderStageFlags::from_raw(
    vk::ShaderStageFlags::VERTEX.as_raw()
        | vk::ShaderStageFlags::GEOMETRY.as_raw()
        | vk::ShaderStageFlags::FRAGMENT.as_raw(),
);

/// The voxelization pipeline. Create once per device; record for any scene and grid.
pub struct Voxelizer {
    gpu: Arc<Gpu>,
    layout: vk::PipelineLayout,
    compute_layout: vk::PipelineLayout,
    /// Every pipeline compiled so far, by shader and specialization.
    pipelines: LazyPipelines<(Shader, Specialization)>,
    grid_set_layout: vk::DescriptorSetLayout,
    material_set_layout: vk::DescriptorSetLayout,
}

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
    /// each, and voxelizes the others itself, one invocation each ([`TriangleSplit`], allocated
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
struct SplitSides {
    split: u32,
    shared: u32,
}

impl SplitSides {
    fn new(split: u32, shared: u32) -> Result<Self> {
        if !(1..=MAX_COMPUTED_SIDE).contains(&split) {
            return Err(Error::InvalidArgument(format!(
                "the hybrid split side is {split} columns; it must be at least 1 and at most {MAX_COMPUTED_SIDE} \
                 (the widest triangle its compute passes walk without tiles; VoxelPath::Compute takes any)"
            )));
        }
        Ok(Self { split, shared })
    }

    /// Whether some triangles can be shared.
    fn shares(self) -> bool {
        self.shared < self.split
    }
}

/// The voxel images and sums one voxelization writes, with the descriptor sets that bind them
/// to a scene.
pub struct VoxelGrid {
    gpu: Arc<Gpu>,
    /// The grid voxelized into.
    pub grid: Grid,
    /// Conservative or thin coverage.
    pub mode: VoxelMode,
    /// What is actually accumulated (emission is dropped for scenes without emitters).
    pub attributes: Attributes,
    /// Stored emission is relative to this (the brightest emitter).
    pub emission_scale: f32,
    /// Dense images, running means or a fragment list.
    pub output: VoxelOutput,
    occupancy: Option<Image>,
    count: Option<Image>,
    /// `VoxelOutput::DenseRunningMean`: each attribute's packed running mean.
    running_means: [Option<Image>; ATTRIBUTES],
    /// `VoxelOutput::Dense`: the albedo and normal sums, and the emission sums.
    sums: [Option<SumWords>; SUM_BUFFERS],
    /// Bound in place of images that are not accumulated; never written.
    placeholder: Option<Image>,
    /// Bound in place of sums that are not accumulated; never written.
    placeholder_sums: SumWords,
    stats: Buffer,
    /// The fragment list, written by address (see glsl/device_arrays.glsl); none for dense
    /// output, and none once given back ([`VoxelGrid::release_fragments`]).
    fragments: Option<FragmentList>,
    /// The scene's vertex and index buffers, whose addresses the parameters hold.
    scene_geometry: [vk::Buffer; 2],
    /// The hybrid path's triangle lists, allocated the first time the grid is voxelized
    /// through it (16 bytes per triangle of the scene).
    split: OnceLock<TriangleSplit>,
    /// The parameters as uploaded to `params_buffer` (the fragment list's address changes when
    /// the list is given back and allocated again).
    params: VoxelizeParams,
    params_buffer: Buffer,
    pool: vk::DescriptorPool,
    grid_set: vk::DescriptorSet,
    material_sets: Vec<vk::DescriptorSet>,
}

/// Sum buffers of a dense grid: the surface's (albedo and normal, side by side, the ones a
/// contribution adds together) and the emission's, apart (its own readers read only it).
const SUM_BUFFERS: usize = 2;

/// The attributes (0 albedo, 1 normal, 2 emission) each sum buffer's records hold, in their
/// order in the record, for a grid accumulating `attributes`: the one statement of the layout
/// that glsl/voxelize_surface.glsl (`add_sums`) writes and the readers read.
fn sum_records(attributes: Attributes) -> [Vec<usize>; SUM_BUFFERS] {
    let held = |candidates: &[(bool, usize)]| candidates.iter().filter(|(held, _)| *held).map(|&(_, a)| a).collect();
    [held(&[(attributes.albedo, 0), (attributes.normal, 1)]), held(&[(attributes.emission, 2)])]
}

/// A dense grid's sums of the attributes of one sum buffer: per voxel (x + n (y + n z)) a record
/// of 3 32-bit words per attribute held, each attribute's red, green and blue sums of its quantized
/// contributions, which the voxelizer adds two at a time where they share an aligned 64-bit
/// word (see glsl/voxelize_surface.glsl); and the texel view of RGBA32UI elements that
/// read-only passes load them through (glsl/dense_sums.glsl). Side by side, one contribution's
/// adds touch one record rather than a word in each of six images.
pub(crate) struct SumWords {
    /// Dropped before the buffer it views.
    pub(crate) texels: TexelView,
    pub(crate) buffer: Buffer,
    /// The attributes a record holds, in order (see `sum_records`).
    attributes: Vec<usize>,
}

/// What a pass reading one attribute of a dense grid binds (`VoxelGrid::albedo_views`,
/// `VoxelGrid::emission_views`).
pub(crate) struct DenseAttributeViews<'a> {
    /// The occupancy bits.
    pub(crate) occupancy: vk::ImageView,
    /// The fragment count (exact sums only).
    pub(crate) count: vk::ImageView,
    /// The packed running mean (`VoxelOutput::DenseRunningMean` only).
    pub(crate) running_mean: vk::ImageView,
    /// The sums as RGBA32UI texels (exact sums only; see glsl/dense_sums.glsl); the attribute
    /// is the first of each record.
    pub(crate) sums: &'a TexelView,
    /// Words per voxel of that record.
    pub(crate) sum_fields: u32,
}

/// Bytes of one voxel's sums of one attribute.
const SUM_BYTES: u64 = 12;
/// Bytes of an element of the sums' texel view: an attribute's sums straddle at most two.
const SUM_TEXEL_BYTES: u64 = 16;

/// Texel-view elements of a sum buffer of `attributes` attributes over `voxels` voxels: whole
/// elements, and one spare, since a reader loads the two elements an attribute's sums may
/// straddle, also past the last voxel's.
fn sum_texels(voxels: u64, attributes: u64) -> u64 {
    (voxels * attributes * SUM_BYTES).div_ceil(SUM_TEXEL_BYTES) + 1
}

impl SumWords {
    fn new(gpu: &Arc<Gpu>, name: &'static str, voxels: u64, attributes: Vec<usize>) -> Result<Self> {
        let bytes = sum_texels(voxels, attributes.len() as u64) * SUM_TEXEL_BYTES;
        let buffer = Buffer::device_array(gpu, name, bytes)?;
        let texels = TexelView::new(&buffer, name, vk::Format::R32G32B32A32_UINT, SUM_TEXEL_BYTES)?;
        Ok(Self { texels, buffer, attributes })
    }

    /// Words per voxel.
    fn fields(&self) -> u32 {
        3 * self.attributes.len() as u32
    }
}

/// The voxel-fragment list and the texel view the octree build reads it through.
struct FragmentList {
    /// Dropped before the buffer it views.
    texels: TexelView,
    buffer: Buffer,
}

/// A fragment list of `capacity` records.
fn fragment_list(gpu: &Arc<Gpu>, capacity: u32) -> Result<FragmentList> {
    let record_bytes = size_of::<VoxelFragment>() as u64;
    let buffer = Buffer::device_array(gpu, "voxel fragments", u64::from(capacity).max(1) * record_bytes)?;
    let texels = TexelView::new(&buffer, "voxel fragments as texels", vk::Format::R32G32B32A32_UINT, record_bytes)?;
    Ok(FragmentList { texels, buffer })
}

impl Voxelizer {
    /// Creates the voxelizer's layouts; each pipeline is compiled the first time a grid needs
    /// it (see `Specialization`).
    pub fn new(gpu: &Arc<Gpu>) -> Result<Self> {
        let storage_image = vk::DescriptorType::STORAGE_IMAGE;
        // The compute path binds the same sets as the rasterised one.
        let frag = vk::ShaderStageFlags::FRAGMENT | vk::ShaderStageFlags::COMPUTE;
        let grid_set_layout = descriptor_set_layout(
            gpu,
            &[
                binding(0, vk::DescriptorType::UNIFORM_BUFFER, 1, vk::ShaderStageFlags::GEOMETRY | frag),
                binding(1, vk::DescriptorType::STORAGE_BUFFER, 1, vk::ShaderStageFlags::GEOMETRY | frag),
                binding(2, vk::DescriptorType::STORAGE_BUFFER, 1, vk::ShaderStageFlags::GEOMETRY | frag),
                binding(3, storage_image, 1, frag),
                binding(4, storage_image, 1, frag),
                binding(5, storage_image, ATTRIBUTES as u32, frag),
                // The scene's vertices and indices as texel buffers, for the compute passes.
                binding(6, vk::DescriptorType::STORAGE_TEXEL_BUFFER, 1, vk::ShaderStageFlags::COMPUTE),
                binding(7, vk::DescriptorType::STORAGE_TEXEL_BUFFER, 1, vk::ShaderStageFlags::COMPUTE),
            ],
        )?;
        let sampler = vk::DescriptorType::COMBINED_IMAGE_SAMPLER;
        let material_set_layout =
            descriptor_set_layout(gpu, &[binding(0, sampler, 1, frag), binding(1, sampler, 1, frag)])?;
        let set_layouts = [grid_set_layout, material_set_layout];
        let push_ranges = [vk::PushConstantRange::default().stage_flags(STAGES).size(size_of::<VoxelizePush>() as u32)];
        let layout = pipeline_layout(gpu, &set_layouts, &push_ranges)?;
        let compute_ranges = [vk::PushConstantRange::default()
            .stage_flags(vk::ShaderStageFlags::COMPUTE)
            .size(size_of::<VoxelizePush>() as u32)];
        let compute_layout = pipeline_layout(gpu, &set_layouts, &compute_ranges)?;
        Ok(Self {
            gpu: gpu.clone(),
            layout,
            compute_layout,
            pipelines: LazyPipelines::new(gpu),
            grid_set_layout,
            material_set_layout,
        })
    }

    /// `shader`'s pipeline specialized for `target`, compiled on first use.
    fn pipeline(&self, shader: Shader, target: &VoxelGrid) -> Result<vk::Pipeline> {
        let specialization = Specialization::of(target);
        self.pipelines.get((shader, specialization), || {
            let gpu = &self.gpu;
            let constants = specialization.constants();
            let compute = |spirv| specialized_compute_pipeline(gpu, self.compute_layout, spirv, &constants);
            let pipeline = match shader {
                Shader::Raster => {
                    let vertex_input = VertexInput::new();
                    let targets = RasterTargets {
                        vertex: shaders::VOXELIZE_VERT,
                        geometry: Some(shaders::VOXELIZE_GEOM),
                        fragment: shaders::VOXELIZE_FRAG,
                        vertex_input: vertex_input.state(),
                        // No attachments: the fragment shader's only outputs are image stores.
                        color_formats: &[],
                        depth: None,
                        constants: &constants,
                    };
                    raster_pipeline(gpu, self.layout, &targets)?
                }
                Shader::Compute => compute(shaders::VOXELIZE_COMP)?,
                Shader::Shared => compute(shaders::VOXELIZE_SHARED_COMP)?,
                Shader::Split => compute(shaders::TRIANGLE_SPLIT_COMP)?,
            };
            Ok(pipeline)
        })
    }

    /// Records the voxelization of `scene` into `target` as two passes of `list`: clear the
    /// target, then rasterise every draw (the geometry-shader path).
    pub fn record(&self, list: &mut PassList<'_>, scene: &GpuScene, target: &VoxelGrid) -> Result<()> {
        self.record_path(list, scene, target, VoxelPath::GeometryShader)
    }

    /// Like [`Voxelizer::record`], through `path`.
    pub fn record_path(
        &self,
        list: &mut PassList<'_>,
        scene: &GpuScene,
        target: &VoxelGrid,
        path: VoxelPath,
    ) -> Result<()> {
        if target.material_sets.len() != scene.material_textures.len()
            || target.scene_geometry != [scene.vertex_buffer.raw, scene.index_buffer.raw]
        {
            return Err(Error::InvalidArgument("the voxel grid was bound to a different scene".into()));
        }
        if matches!(target.output, VoxelOutput::FragmentList { .. }) && target.fragments.is_none() {
            return Err(Error::InvalidArgument(
                "the grid's fragment list was given back (VoxelGrid::release_fragments): restore it before voxelizing"
                    .into(),
            ));
        }
        let split = match path {
            VoxelPath::Hybrid { split_side, shared_side } => {
                Some((target.triangle_split(scene)?, SplitSides::new(split_side, shared_side)?))
            }
            VoxelPath::GeometryShader | VoxelPath::Compute => None,
        };
        let cleared: Vec<Use> = target
            .images()
            .map(|image| Use::image(image, Access::TransferWrite).discard())
            .chain(target.sum_buffers().map(|buffer| Use::buffer(buffer, Access::TransferWrite)))
            .chain([Use::buffer(&target.stats, Access::TransferWrite)])
            .chain(split.iter().map(|(split, _)| Use::buffer(split.unit_buffer(), Access::TransferWrite)))
            .collect();
        list.pass("voxelize: clear", &cleared, |cmd| {
            target.record_clear(cmd);
            split.map_or(Ok(()), |(split, _)| split.record_reset(&self.gpu, cmd, scene))
        })?;
        let written = |access: Access| -> Vec<Use> {
            target
                .dense_uses(access)
                .chain([Use::buffer(&target.stats, access)])
                .chain(target.fragments.iter().map(|fragments| Use::buffer(&fragments.buffer, access)))
                .collect()
        };
        let Some((split, sides)) = split else {
            if path == VoxelPath::GeometryShader {
                list.pass("voxelize: rasterize", &written(Access::GraphicsWrite), |cmd| {
                    self.record_draws(cmd, scene, target, None)
                })?;
            } else {
                list.pass("voxelize: compute", &written(Access::ComputeWrite), |cmd| {
                    self.record_dispatches(cmd, scene, target)
                })?;
            }
            return Ok(());
        };
        let units = split.unit_buffer();
        let mut split_uses = written(Access::ComputeWrite);
        split_uses.extend([
            Use::buffer(units, Access::ComputeWrite),
            Use::buffer(split.shared_triangles(), Access::ComputeWrite),
            Use::buffer(split.large_indices(), Access::ComputeWrite),
        ]);
        list.pass("voxelize: split, compute small", &split_uses, |cmd| {
            self.record_split(cmd, scene, target, split, sides)
        })?;
        let mut large_uses = written(Access::GraphicsWrite);
        large_uses
            .extend([Use::buffer(units, Access::IndirectArgs), Use::buffer(split.large_indices(), Access::IndexRead)]);
        list.pass("voxelize: rasterize large", &large_uses, |cmd| self.record_draws(cmd, scene, target, Some(split)))?;
        if sides.shares() {
            let mut shared_uses = written(Access::ComputeWrite);
            shared_uses.extend([
                Use::buffer(units, Access::IndirectArgs),
                Use::buffer(units, Access::ComputeRead),
                Use::buffer(split.shared_triangles(), Access::ComputeRead),
            ]);
            list.pass("voxelize: compute shared", &shared_uses, |cmd| self.record_shared(cmd, scene, target, split))?;
        }
        Ok(())
    }

    /// Binds one of the compute pipelines and the grid's set.
    fn bind_compute(&self, cmd: vk::CommandBuffer, shader: Shader, target: &VoxelGrid) -> Result<()> {
        let pipeline = self.pipeline(shader, target)?;
        let device = &self.gpu.device;
        let bind_point = vk::PipelineBindPoint::COMPUTE;
        // SAFETY: cmd is recording outside a render pass; the grid set matches the layout.
        unsafe {
            device.cmd_bind_pipeline(cmd, bind_point, pipeline);
            device.cmd_bind_descriptor_sets(cmd, bind_point, self.compute_layout, 0, &[target.grid_set], &[]);
        }
        Ok(())
    }

    /// Binds draw `draw`'s material set and pushes `push`, for the compute pipeline bound.
    fn bind_draw(
        &self,
        cmd: vk::CommandBuffer,
        target: &VoxelGrid,
        draw: &DrawCommand,
        push: &VoxelizePush,
    ) -> Result<()> {
        let device = &self.gpu.device;
        let material_set = target.material_set(draw.material)?;
        // SAFETY: a compute pipeline of this layout is bound; the material set matches set 1 and
        // the push constants fit the layout's range.
        unsafe {
            let bind_point = vk::PipelineBindPoint::COMPUTE;
            device.cmd_bind_descriptor_sets(cmd, bind_point, self.compute_layout, 1, &[material_set], &[]);
            let stages = vk::ShaderStageFlags::COMPUTE;
            device.cmd_push_constants(cmd, self.compute_layout, stages, 0, bytemuck::bytes_of(push));
        }
        Ok(())
    }

    /// The split pass (glsl/triangle_split.comp): one dispatch per unit, one invocation per
    /// triangle, which lists the large and shared triangles and voxelizes the small ones.
    fn record_split(
        &self,
        cmd: vk::CommandBuffer,
        scene: &GpuScene,
        target: &VoxelGrid,
        split: &TriangleSplit,
        sides: SplitSides,
    ) -> Result<()> {
        self.bind_compute(cmd, Shader::Split, target)?;
        for (index, unit) in split.units().iter().enumerate() {
            let draw = &scene.draws[unit.draw];
            let push = VoxelizePush {
                first_index: unit.first_index,
                triangle_count: unit.triangles,
                split_side: sides.split,
                shared_side: sides.shared,
                split_unit: split.unit_address(index)?,
                ..VoxelizePush::for_draw(&target.grid, draw)?
            };
            self.bind_draw(cmd, target, draw, &push)?;
            // SAFETY: the pipeline and sets are bound.
            unsafe { self.gpu.device.cmd_dispatch(cmd, unit.triangles.div_ceil(VOXELIZE_GROUP_SIZE), 1, 1) };
        }
        Ok(())
    }

    /// The split's shared triangles (glsl/voxelize_shared.comp): one indirect dispatch per
    /// unit.
    fn record_shared(
        &self,
        cmd: vk::CommandBuffer,
        scene: &GpuScene,
        target: &VoxelGrid,
        split: &TriangleSplit,
    ) -> Result<()> {
        self.bind_compute(cmd, Shader::Shared, target)?;
        for (index, unit) in split.units().iter().enumerate() {
            let draw = &scene.draws[unit.draw];
            let push =
                VoxelizePush { split_unit: split.unit_address(index)?, ..VoxelizePush::for_draw(&target.grid, draw)? };
            self.bind_draw(cmd, target, draw, &push)?;
            let offset = TriangleSplit::dispatch_offset(index);
            // SAFETY: the unit buffer has INDIRECT_BUFFER usage and holds the command.
            unsafe { self.gpu.device.cmd_dispatch_indirect(cmd, split.unit_buffer().raw, offset) };
        }
        Ok(())
    }

    /// The compute path alone (glsl/voxelize.comp): one dispatch per draw, one invocation per
    /// triangle and column tile.
    fn record_dispatches(&self, cmd: vk::CommandBuffer, scene: &GpuScene, target: &VoxelGrid) -> Result<()> {
        let device = &self.gpu.device;
        self.bind_compute(cmd, Shader::Compute, target)?;
        // Draws beyond one dispatch's workgroup limit go in several, as the split's units do.
        for unit in dispatch_units(&self.gpu, &scene.draws)? {
            let draw = &scene.draws[unit.draw];
            let model_to_grid = target.grid.model_to_grid(draw.transform);
            let tiles = column_tiles(model_to_grid, draw.max_triangle_extent, target.grid.resolution);
            let push = VoxelizePush {
                first_index: unit.first_index,
                triangle_count: unit.triangles,
                ..VoxelizePush::for_draw(&target.grid, draw)?
            };
            self.bind_draw(cmd, target, draw, &push)?;
            // SAFETY: the pipeline and sets are bound.
            unsafe { device.cmd_dispatch(cmd, unit.triangles.div_ceil(VOXELIZE_GROUP_SIZE), tiles, tiles) };
        }
        Ok(())
    }

    /// The geometry-shader path: every draw, or in the split one indirect draw of each unit's
    /// large triangles.
    fn record_draws(
        &self,
        cmd: vk::CommandBuffer,
        scene: &GpuScene,
        target: &VoxelGrid,
        split: Option<&TriangleSplit>,
    ) -> Result<()> {
        let device = &self.gpu.device;
        let n = target.grid.resolution;
        let extent = vk::Extent2D { width: n, height: n };
        let rendering = vk::RenderingInfo::default()
            .render_area(vk::Rect2D { offset: vk::Offset2D::default(), extent })
            .layer_count(1);
        let viewport =
            [vk::Viewport { x: 0.0, y: 0.0, width: n as f32, height: n as f32, min_depth: 0.0, max_depth: 1.0 }];
        let scissor = [vk::Rect2D { offset: vk::Offset2D::default(), extent }];
        let index_buffer = split.map_or(scene.index_buffer.raw, |split| split.large_indices().raw);
        let pipeline = self.pipeline(Shader::Raster, target)?;
        // SAFETY: cmd is recording outside a render pass; every bound object outlives the
        // submission (the caller keeps scene and target alive until it completes).
        unsafe {
            device.cmd_begin_rendering(cmd, &rendering);
            device.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::GRAPHICS, pipeline);
            device.cmd_set_viewport(cmd, 0, &viewport);
            device.cmd_set_scissor(cmd, 0, &scissor);
            device.cmd_bind_vertex_buffers(cmd, 0, &[scene.vertex_buffer.raw], &[0]);
            device.cmd_bind_index_buffer(cmd, index_buffer, 0, vk::IndexType::UINT32);
            device.cmd_bind_descriptor_sets(
                cmd,
                vk::PipelineBindPoint::GRAPHICS,
                self.layout,
                0,
                &[target.grid_set],
                &[],
            );
        }
        let begin_draw = |draw: &DrawCommand| -> Result<()> {
            let material_set = target.material_set(draw.material)?;
            let push = VoxelizePush::for_draw(&target.grid, draw)?;
            // SAFETY: inside the render pass begun above, with the pipeline bound.
            unsafe {
                device.cmd_bind_descriptor_sets(
                    cmd,
                    vk::PipelineBindPoint::GRAPHICS,
                    self.layout,
                    1,
                    &[material_set],
                    &[],
                );
                device.cmd_push_constants(cmd, self.layout, STAGES, 0, bytemuck::bytes_of(&push));
            }
            Ok(())
        };
        let drawn = match split {
            Some(split) => split.units().iter().enumerate().try_for_each(|(index, unit)| {
                begin_draw(&scene.draws[unit.draw])?;
                let (buffer, offset) = (split.unit_buffer().raw, TriangleSplit::draw_offset(index));
                let stride = size_of::<SplitUnit>() as u32;
                // SAFETY: the unit buffer has INDIRECT_BUFFER usage and holds the command; the
                // large list bound as the index buffer holds every index it names.
                unsafe { device.cmd_draw_indexed_indirect(cmd, buffer, offset, 1, stride) };
                Ok(())
            }),
            None => scene.draws.iter().try_for_each(|draw| {
                begin_draw(draw)?;
                // SAFETY: inside the render pass, with the pipeline, buffers and sets bound.
                unsafe { device.cmd_draw_indexed(cmd, draw.index_count, 1, draw.first_index, draw.vertex_offset, 0) };
                Ok(())
            }),
        };
        // SAFETY: closes the render pass begun above, also when a draw failed.
        unsafe { device.cmd_end_rendering(cmd) };
        drawn
    }
}

impl Drop for Voxelizer {
    fn drop(&mut self) {
        // SAFETY: the owner guarantees no submission using the layouts is pending.
        unsafe {
            let device = &self.gpu.device;
            device.destroy_pipeline_layout(self.layout, None);
            device.destroy_pipeline_layout(self.compute_layout, None);
            device.destroy_descriptor_set_layout(self.grid_set_layout, None);
            device.destroy_descriptor_set_layout(self.material_set_layout, None);
        }
    }
}

/// Column tiles per axis the compute path needs for the draw's largest triangle: a model-space
/// box side `extent` spans at most `extent` times the largest row sum of |model_to_grid| voxels
/// along any grid axis, and a box of s voxels touches at most s + 2 columns; never more than the
/// grid's.
fn column_tiles(model_to_grid: glam::Mat4, extent: f32, resolution: u32) -> u32 {
    // Rounding in the bound's own arithmetic, far above f32's epsilon.
    const SAFETY: f32 = 1.001;
    let m = model_to_grid.transpose();
    let stretch =
        [m.x_axis, m.y_axis, m.z_axis].map(|row| row.truncate().abs().element_sum()).into_iter().fold(0.0, f32::max);
    let grid_tiles = resolution.div_ceil(VOXELIZE_TILE);
    let columns = extent * stretch * SAFETY + 2.0;
    if columns.is_finite() { ((columns / VOXELIZE_TILE as f32).ceil() as u32).clamp(1, grid_tiles) } else { grid_tiles }
}

/// Bytes a voxel grid of this resolution takes on the GPU, for the memory check: occupancy,
/// and with attributes a 4-byte count and three 4-byte sums per attribute and voxel.
pub fn grid_bytes(resolution: u32, attributes: Attributes) -> u64 {
    let n = u64::from(resolution);
    let words_x = n.div_ceil(u64::from(OCCUPANCY_BITS_PER_WORD));
    let per_voxel = if attributes.any() {
        4 + SUM_BYTES
            * [attributes.albedo, attributes.normal, attributes.emission].iter().filter(|&&a| a).count() as u64
    } else {
        0
    };
    4 * words_x * n * n + per_voxel * n * n * n
}

/// Bytes a running-mean voxel grid takes: occupancy and one word per attribute and voxel.
pub fn running_mean_grid_bytes(resolution: u32, attributes: Attributes) -> u64 {
    let n = u64::from(resolution);
    let words_x = n.div_ceil(u64::from(OCCUPANCY_BITS_PER_WORD));
    let images = [attributes.albedo, attributes.normal, attributes.emission].iter().filter(|&&a| a).count() as u64;
    4 * (words_x * n * n + images * n * n * n)
}

/// Fraction of the device-local heap a voxel grid may take; the rest is left to the scene, the
/// readback staging and the caller's own resources.
const GRID_MEMORY_BUDGET: f64 = 0.75;

impl VoxelGrid {
    /// Allocates the dense images for `grid` and binds them, with `scene`'s materials, for
    /// `voxelizer`.
    pub fn new(
        gpu: &Arc<Gpu>,
        voxelizer: &Voxelizer,
        scene: &GpuScene,
        grid: Grid,
        mode: VoxelMode,
        requested: Attributes,
    ) -> Result<Self> {
        Self::with_output(gpu, voxelizer, scene, grid, mode, requested, VoxelOutput::Dense)
    }

    /// Like [`VoxelGrid::new`], writing `output`: dense images or a voxel-fragment list.
    pub fn with_output(
        gpu: &Arc<Gpu>,
        voxelizer: &Voxelizer,
        scene: &GpuScene,
        grid: Grid,
        mode: VoxelMode,
        requested: Attributes,
        output: VoxelOutput,
    ) -> Result<Self> {
        let attributes = Attributes { emission: requested.emission && scene.max_emission > 0.0, ..requested };
        check_limits(gpu, grid.resolution, attributes, output)?;
        let dense = !matches!(output, VoxelOutput::FragmentList { .. });
        let running_mean = output == VoxelOutput::DenseRunningMean;
        let n = grid.resolution;
        let usage =
            vk::ImageUsageFlags::STORAGE | vk::ImageUsageFlags::TRANSFER_DST | vk::ImageUsageFlags::TRANSFER_SRC;
        let image = |name: &str, width: u32| {
            Image::new(
                gpu,
                name,
                vk::ImageType::TYPE_3D,
                vk::Extent3D { width, height: n, depth: n },
                vk::Format::R32_UINT,
                1,
                usage,
            )
        };
        let occupancy = if dense { Some(image("voxel occupancy", n.div_ceil(OCCUPANCY_BITS_PER_WORD))?) } else { None };
        let count =
            if dense && !running_mean && attributes.any() { Some(image("voxel fragment count", n)?) } else { None };
        let enabled = [attributes.albedo, attributes.normal, attributes.emission];
        let names = ["albedo", "normal", "emission"];
        let mut running_means: [Option<Image>; ATTRIBUTES] = Default::default();
        for a in 0..ATTRIBUTES {
            if running_mean && enabled[a] {
                running_means[a] = Some(image(&format!("voxel {} running mean", names[a]), n)?);
            }
        }
        let mut sums: [Option<SumWords>; SUM_BUFFERS] = Default::default();
        if dense && !running_mean {
            let names = ["voxel albedo and normal sums", "voxel emission sums"];
            for ((slot, held), name) in sums.iter_mut().zip(sum_records(attributes)).zip(names) {
                if !held.is_empty() {
                    *slot = Some(SumWords::new(gpu, name, u64::from(n).pow(3), held)?);
                }
            }
        }
        let placeholder_sums = SumWords::new(gpu, "voxel placeholder sums", 1, vec![0])?;
        let placeholder = if occupancy.is_none() || count.is_none() || running_means.iter().any(Option::is_none) {
            Some(Image::new(
                gpu,
                "voxel placeholder",
                vk::ImageType::TYPE_3D,
                vk::Extent3D { width: 1, height: 1, depth: 1 },
                vk::Format::R32_UINT,
                1,
                usage,
            )?)
        } else {
            None
        };
        let emission_scale = if attributes.emission { scene.max_emission } else { 1.0 };
        let fragments = match output {
            VoxelOutput::FragmentList { capacity } => Some(fragment_list(gpu, capacity)?),
            VoxelOutput::Dense | VoxelOutput::DenseRunningMean => None,
        };
        let mut params = VoxelizeParams {
            resolution: n,
            emission_scale,
            fragment_capacity: match output {
                VoxelOutput::FragmentList { capacity } => capacity,
                VoxelOutput::Dense | VoxelOutput::DenseRunningMean => 0,
            },
            pad0: 0,
            fragments: fragments.as_ref().map(|list| list.buffer.device_address()).transpose()?.unwrap_or(0),
            ..Default::default()
        };
        let addresses = [&mut params.surface_sums, &mut params.emission_sums];
        for (address, words) in addresses.into_iter().zip(&sums) {
            if let Some(words) = words {
                *address = words.buffer.device_address()?;
            }
        }
        let params_buffer = Buffer::with_data(gpu, "voxelize params", &[params], vk::BufferUsageFlags::UNIFORM_BUFFER)?;
        let stats = Buffer::new(
            gpu,
            "voxelize stats",
            size_of::<VoxelizeStats>() as u64,
            vk::BufferUsageFlags::STORAGE_BUFFER | vk::BufferUsageFlags::TRANSFER_DST,
            MemoryLocation::GpuToCpu,
        )?;

        let device = &gpu.device;
        let materials = scene.material_textures.len() as u32;
        let pool = descriptor_pool(
            device,
            1 + materials,
            &[
                vk::DescriptorPoolSize { ty: vk::DescriptorType::UNIFORM_BUFFER, descriptor_count: 1 },
                vk::DescriptorPoolSize { ty: vk::DescriptorType::STORAGE_BUFFER, descriptor_count: 2 },
                vk::DescriptorPoolSize {
                    ty: vk::DescriptorType::STORAGE_IMAGE,
                    descriptor_count: 2 + ATTRIBUTES as u32,
                },
                vk::DescriptorPoolSize {
                    ty: vk::DescriptorType::COMBINED_IMAGE_SAMPLER,
                    descriptor_count: 2 * materials.max(1),
                },
                vk::DescriptorPoolSize { ty: vk::DescriptorType::STORAGE_TEXEL_BUFFER, descriptor_count: 2 },
            ],
        )?;
        let mut voxel_grid = Self {
            gpu: gpu.clone(),
            grid,
            mode,
            attributes,
            emission_scale,
            output,
            occupancy,
            count,
            running_means,
            sums,
            placeholder,
            placeholder_sums,
            stats,
            fragments,
            scene_geometry: [scene.vertex_buffer.raw, scene.index_buffer.raw],
            split: OnceLock::new(),
            params,
            params_buffer,
            pool,
            grid_set: vk::DescriptorSet::null(),
            material_sets: Vec::new(),
        };
        voxel_grid.grid_set = allocate_sets(device, pool, &[voxelizer.grid_set_layout])?[0];
        voxel_grid.material_sets =
            allocate_sets(device, pool, &vec![voxelizer.material_set_layout; materials as usize])?;
        voxel_grid.write_descriptors(scene);
        Ok(voxel_grid)
    }

    /// The hybrid split's lists for `scene` (the grid's own), allocated on first use.
    fn triangle_split(&self, scene: &GpuScene) -> Result<&TriangleSplit> {
        if let Some(split) = self.split.get() {
            return Ok(split);
        }
        let split = TriangleSplit::new(&self.gpu, scene)?;
        Ok(self.split.get_or_init(|| split))
    }

    /// How the last voxelization through the hybrid path split the triangles; `None` when the
    /// grid was never voxelized through it.
    pub fn read_split_counts(&self) -> Result<Option<SplitCounts>> {
        self.split.get().map(TriangleSplit::read_counts).transpose()
    }

    /// GPU memory held by the hybrid split's lists (0 until the grid is voxelized through the
    /// hybrid path, and once given back).
    pub fn split_bytes(&self) -> u64 {
        self.split.get().map_or(0, TriangleSplit::bytes)
    }

    /// Gives back the hybrid split's lists (no voxelization that uses them may be in flight);
    /// the next voxelization through the hybrid path allocates them again.
    pub fn release_split(&mut self) {
        self.split.take();
    }

    fn material_set(&self, material: u32) -> Result<vk::DescriptorSet> {
        self.material_sets.get(material as usize).copied().ok_or_else(|| {
            Error::InvalidArgument(format!("draw uses material {material} of {}", self.material_sets.len()))
        })
    }

    fn placeholder_view(&self) -> vk::ImageView {
        self.placeholder.as_ref().map_or(vk::ImageView::null(), |p| p.view)
    }

    fn write_descriptors(&self, scene: &GpuScene) {
        let buffer = |b: &Buffer| [vk::DescriptorBufferInfo { buffer: b.raw, offset: 0, range: vk::WHOLE_SIZE }];
        let storage = |view: vk::ImageView| vk::DescriptorImageInfo {
            sampler: vk::Sampler::null(),
            image_view: view,
            image_layout: vk::ImageLayout::GENERAL,
        };
        let params = buffer(&self.params_buffer);
        let materials = buffer(&scene.material_buffer);
        let (vertex_texels, index_texels) = ([scene.vertex_texels.raw], [scene.index_texels.raw]);
        let stats = buffer(&self.stats);
        let occupancy = [storage(self.occupancy.as_ref().map_or(self.placeholder_view(), |o| o.view))];
        let count = [storage(self.count.as_ref().map_or(self.placeholder_view(), |c| c.view))];
        let running_means: Vec<_> = self
            .running_means
            .iter()
            .map(|image| storage(image.as_ref().map_or(self.placeholder_view(), |image| image.view)))
            .collect();
        let write = |binding: u32, kind: vk::DescriptorType| {
            vk::WriteDescriptorSet::default().dst_set(self.grid_set).dst_binding(binding).descriptor_type(kind)
        };
        let mut writes = vec![
            write(0, vk::DescriptorType::UNIFORM_BUFFER).buffer_info(&params),
            write(1, vk::DescriptorType::STORAGE_BUFFER).buffer_info(&materials),
            write(2, vk::DescriptorType::STORAGE_BUFFER).buffer_info(&stats),
            write(3, vk::DescriptorType::STORAGE_IMAGE).image_info(&occupancy),
            write(4, vk::DescriptorType::STORAGE_IMAGE).image_info(&count),
            write(5, vk::DescriptorType::STORAGE_IMAGE).image_info(&running_means),
            write(6, vk::DescriptorType::STORAGE_TEXEL_BUFFER).texel_buffer_view(&vertex_texels),
            write(7, vk::DescriptorType::STORAGE_TEXEL_BUFFER).texel_buffer_view(&index_texels),
        ];
        let sampled: Vec<[vk::DescriptorImageInfo; 2]> = scene
            .material_textures
            .iter()
            .map(|t| {
                let info = |(view, sampler): (vk::ImageView, vk::Sampler)| vk::DescriptorImageInfo {
                    sampler,
                    image_view: view,
                    image_layout: vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL,
                };
                [info(t.base_color), info(t.emissive)]
            })
            .collect();
        for (set, infos) in self.material_sets.iter().zip(&sampled) {
            writes.push(
                vk::WriteDescriptorSet::default()
                    .dst_set(*set)
                    .dst_binding(0)
                    .descriptor_type(vk::DescriptorType::COMBINED_IMAGE_SAMPLER)
                    .image_info(infos),
            );
        }
        // SAFETY: every set, buffer and view referenced is alive and matches its binding.
        unsafe { self.gpu.device.update_descriptor_sets(&writes, &[]) };
    }

    /// Every image the grid holds (occupancy, count, running means and the placeholder).
    pub fn images(&self) -> impl Iterator<Item = &Image> {
        self.occupancy
            .iter()
            .chain(self.count.iter())
            .chain(self.running_means.iter().flatten())
            .chain(self.placeholder.iter())
    }

    /// Every buffer of sums the grid holds, with the placeholder.
    pub fn sum_buffers(&self) -> impl Iterator<Item = &Buffer> {
        self.sums.iter().flatten().chain([&self.placeholder_sums]).map(|words| &words.buffer)
    }

    /// What a pass that reads the dense grid's images and sums with `access` uses.
    pub(crate) fn dense_uses(&self, access: Access) -> impl Iterator<Item = Use<'_>> {
        self.images()
            .map(move |image| Use::image(image, access))
            .chain(self.sum_buffers().map(move |b| Use::buffer(b, access)))
    }

    fn record_clear(&self, cmd: vk::CommandBuffer) {
        let device = &self.gpu.device;
        for image in self.images() {
            // SAFETY: the pass list put the image in GENERAL layout; it supports transfer writes.
            unsafe {
                device.cmd_clear_color_image(
                    cmd,
                    image.raw,
                    vk::ImageLayout::GENERAL,
                    &vk::ClearColorValue { uint32: [0; 4] },
                    &[crate::vk::color_range(1)],
                )
            };
        }
        for buffer in self.sum_buffers().chain([&self.stats]) {
            // SAFETY: the stats and sum buffers were created with TRANSFER_DST.
            unsafe { device.cmd_fill_buffer(cmd, buffer.raw, 0, vk::WHOLE_SIZE, 0) };
        }
    }

    /// GPU memory held by the voxel images and sums.
    pub fn bytes(&self) -> u64 {
        self.images().map(Image::bytes).sum::<u64>() + self.sum_buffers().map(|buffer| buffer.size).sum::<u64>()
    }

    /// Whether the attributes are packed running means rather than exact sums and a count.
    pub fn running_mean(&self) -> bool {
        self.output == VoxelOutput::DenseRunningMean
    }

    /// What passes that read a dense grid's attribute `attribute` (0 albedo, 2 emission; each
    /// the first of its sum buffer `buffer`) bind: the occupancy and count images, the
    /// running-mean image and the sums, each falling back to the grid's placeholder where the
    /// grid lacks it (for passes that bind them all and read only what exists).
    fn attribute_views(&self, attribute: usize, buffer: usize) -> DenseAttributeViews<'_> {
        let or_placeholder = |image: Option<&Image>| image.map_or(self.placeholder_view(), |image| image.view);
        let sums = self.sums[buffer].as_ref().unwrap_or(&self.placeholder_sums);
        DenseAttributeViews {
            occupancy: or_placeholder(self.occupancy.as_ref()),
            count: or_placeholder(self.count.as_ref()),
            running_mean: or_placeholder(self.running_means[attribute].as_ref()),
            sums: &sums.texels,
            sum_fields: sums.fields(),
        }
    }

    /// The views for the emission (see `attribute_views`); its sums are a record of their own
    /// (3 words a voxel).
    pub(crate) fn emission_views(&self) -> DenseAttributeViews<'_> {
        self.attribute_views(2, 1)
    }

    /// The occupancy image of a dense grid.
    pub fn occupancy_image(&self) -> Option<&Image> {
        self.occupancy.as_ref()
    }

    /// The views for the albedo of a dense grid that accumulated it (see `attribute_views`).
    pub(crate) fn albedo_views(&self) -> Option<DenseAttributeViews<'_>> {
        // Albedo, when summed, is the first attribute of the surface record.
        let accumulated = self.attributes.albedo && (self.sums[0].is_some() || self.running_means[0].is_some());
        (self.occupancy.is_some() && accumulated).then(|| self.attribute_views(0, 0))
    }

    /// The statistics of the last completed voxelization.
    pub fn read_stats(&self) -> Result<VoxelizeStats> {
        Ok(self.stats.read::<VoxelizeStats>()?.first().copied().unwrap_or_default())
    }

    /// The statistics buffer (its `fragment_count` drives the octree's indirect dispatches).
    pub fn stats_buffer(&self) -> &Buffer {
        &self.stats
    }

    /// The voxel-fragment list (none for dense output, and none once given back).
    pub fn fragment_buffer(&self) -> Option<&Buffer> {
        self.fragments.as_ref().map(|fragments| &fragments.buffer)
    }

    /// The fragment list as a texel buffer of RGBA32UI records, for the octree build.
    pub(crate) fn fragment_texels(&self) -> Option<&TexelView> {
        self.fragments.as_ref().map(|fragments| &fragments.texels)
    }

    /// Gives back the fragment list once the structure built from it is complete (no
    /// voxelization or build that uses it may be in flight); voxelizing again needs
    /// [`VoxelGrid::restore_fragments`]. Dense output has none.
    pub fn release_fragments(&mut self) -> Result<()> {
        if self.fragments.take().is_some() {
            // A stray access then faults at address 0 instead of reaching freed memory.
            self.params.fragments = 0;
            self.params_buffer.write(&[self.params])?;
        }
        Ok(())
    }

    /// Allocates the fragment list again after [`VoxelGrid::release_fragments`] (a no-op while
    /// it is held, and for dense output).
    pub fn restore_fragments(&mut self) -> Result<()> {
        if let (VoxelOutput::FragmentList { capacity }, None) = (self.output, &self.fragments) {
            let fragments = fragment_list(&self.gpu, capacity)?;
            self.params.fragments = fragments.buffer.device_address()?;
            self.params_buffer.write(&[self.params])?;
            self.fragments = Some(fragments);
        }
        Ok(())
    }

    /// Copies every voxel image, the sums and the statistics back to the host. Call after
    /// the recording that voxelized into this grid completed.
    pub fn read_back(&self) -> Result<VoxelData> {
        let Some(occupancy) = &self.occupancy else {
            return Err(Error::InvalidArgument(
                "read_back needs dense output; this grid writes a fragment list".into(),
            ));
        };
        let occupancy = occupancy.download::<u32>()?;
        let count = self.count.as_ref().map(Image::download::<u32>).transpose()?;
        let mut sums: [Option<Vec<u32>>; 3 * ATTRIBUTES] = Default::default();
        for a in 0..ATTRIBUTES {
            if let Some(packed) = &self.running_means[a] {
                sums[3 * a] = Some(packed.download::<u32>()?);
            }
        }
        let voxels = (self.grid.resolution as usize).pow(3);
        for words in self.sums.iter().flatten() {
            let records = words.buffer.download::<u32>()?;
            let fields = words.fields() as usize;
            for (position, &a) in words.attributes.iter().enumerate() {
                for c in 0..3 {
                    let of_voxel = |record: &[u32]| record[3 * position + c];
                    sums[3 * a + c] = Some(records.chunks_exact(fields).take(voxels).map(of_voxel).collect());
                }
            }
        }
        let stats = self.stats.read::<VoxelizeStats>()?.first().copied().unwrap_or_default();
        Ok(VoxelData {
            grid: self.grid,
            mode: self.mode,
            running_mean: self.running_mean(),
            emission_scale: self.emission_scale,
            occupancy,
            count,
            sums,
            stats,
        })
    }
}

impl Drop for VoxelGrid {
    fn drop(&mut self) {
        // SAFETY: the owner guarantees no submission using the sets is pending.
        unsafe { self.gpu.device.destroy_descriptor_pool(self.pool, None) };
    }
}

fn check_limits(gpu: &Gpu, resolution: u32, attributes: Attributes, output: VoxelOutput) -> Result<()> {
    let limits = &gpu.properties.limits;
    let max_resolution = limits
        .max_image_dimension3_d
        .min(limits.max_framebuffer_width)
        .min(limits.max_framebuffer_height)
        .min(limits.max_viewport_dimensions[0])
        .min(limits.max_viewport_dimensions[1]);
    if resolution > max_resolution {
        return Err(Error::Limit {
            what: "grid resolution",
            requested: u64::from(resolution),
            limit: u64::from(max_resolution),
            why: "the device's 3D image, framebuffer and viewport limits",
        });
    }
    let bytes = match output {
        VoxelOutput::Dense => {
            let widest = sum_records(attributes).iter().map(Vec::len).max().unwrap_or(0);
            let elements = sum_texels(u64::from(resolution).pow(3), widest as u64);
            let limit = u64::from(limits.max_texel_buffer_elements);
            if attributes.any() && elements > limit {
                return Err(Error::Limit {
                    what: "16-byte texels of a dense grid's sum records",
                    requested: elements,
                    limit,
                    why: "maxTexelBufferElements of the device: the filters read the sums through a texel buffer",
                });
            }
            grid_bytes(resolution, attributes)
        }
        VoxelOutput::DenseRunningMean => running_mean_grid_bytes(resolution, attributes),
        VoxelOutput::FragmentList { capacity } => {
            let max_resolution = 1u32 << FRAGMENT_POSITION_BITS;
            if resolution > max_resolution {
                return Err(Error::Limit {
                    what: "grid resolution for a fragment list",
                    requested: u64::from(resolution),
                    limit: u64::from(max_resolution),
                    why: "fragment positions pack 10 bits per axis",
                });
            }
            let bytes = u64::from(capacity) * size_of::<VoxelFragment>() as u64;
            gpu.check_buffer_size("voxel fragment list in bytes", bytes)?;
            bytes
        }
    };
    let budget = (gpu.device_local_bytes() as f64 * GRID_MEMORY_BUDGET) as u64;
    if bytes > budget {
        return Err(Error::Limit {
            what: "voxel grid memory in bytes",
            requested: bytes,
            limit: budget,
            why: "GRID_MEMORY_BUDGET of the device-local heap; lower the resolution or the attributes",
        });
    }
    Ok(())
}
