//! A voxel grid's storage: the images, sum records or fragment list one voxelization writes,
//! with the descriptor sets that bind them to a scene, and the limits they are checked against.

use std::sync::{Arc, OnceLock};

use ash::vk;
use gpu_allocator::MemoryLocation;

use super::pipelines::Voxelizer;
use super::types::*;
use crate::error::{Error, Result};
use crate::gpu_constants::{FRAGMENT_POSITION_BITS, OCCUPANCY_BITS_PER_WORD};
use crate::grid::Grid;
use crate::passes::triangle_split::{SplitCounts, TriangleSplit};
use crate::scene::GpuScene;
use crate::vk::pipeline::{Bound, allocate_sets, descriptor_pool};
use crate::vk::{Access, Buffer, Gpu, Image, TexelView, Use};
use crate::voxels::{VoxelMode, VoxelizeStats};

/// The voxel images and sums one voxelization writes, with the descriptor sets that bind them
/// to a scene.
pub struct VoxelGrid {
    pub(super) gpu: Arc<Gpu>,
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
    pub(super) occupancy: Option<Image>,
    pub(super) count: Option<Image>,
    /// `VoxelOutput::DenseRunningMean`: each attribute's packed running mean.
    pub(super) running_means: [Option<Image>; ATTRIBUTES],
    /// `VoxelOutput::Dense`: the albedo and normal sums, and the emission sums.
    pub(super) sums: [Option<SumWords>; SUM_BUFFERS],
    /// Bound in place of images that are not accumulated; never written.
    pub(super) placeholder: Option<Image>,
    /// Bound in place of sums that are not accumulated; never written.
    pub(super) placeholder_sums: SumWords,
    pub(super) stats: Buffer,
    /// The fragment list, written by address (see glsl/device_arrays.glsl); none for dense
    /// output, and none once given back ([`VoxelGrid::release_fragments`]).
    pub(super) fragments: Option<FragmentList>,
    /// The scene's vertex and index buffers, whose addresses the parameters hold.
    pub(super) scene_geometry: [vk::Buffer; 2],
    /// The hybrid path's triangle lists, allocated the first time the grid is voxelized
    /// through it (16 bytes per triangle of the scene).
    pub(super) split: OnceLock<TriangleSplit>,
    /// The parameters as uploaded to `params_buffer` (the fragment list's address changes when
    /// the list is given back and allocated again).
    pub(super) params: VoxelizeParams,
    pub(super) params_buffer: Buffer,
    pub(super) pool: vk::DescriptorPool,
    pub(super) grid_set: vk::DescriptorSet,
    pub(super) material_sets: Vec<vk::DescriptorSet>,
}

/// Sum buffers of a dense grid: the surface's (albedo and normal, side by side, the ones a
/// contribution adds together) and the emission's, apart (its own readers read only it).
const SUM_BUFFERS: usize = 2;

/// The attributes (0 albedo, 1 normal, 2 emission) each sum buffer's records hold, in their
/// order in the record, for a grid accumulating `attributes`: the one statement of the layout
/// that glsl/voxelize_surface.glsl (`add_sums`) writes and the readers read.
pub(super) fn sum_records(attributes: Attributes) -> [Vec<usize>; SUM_BUFFERS] {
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
    pub(super) attributes: Vec<usize>,
}

/// What a pass reading one attribute of a dense grid binds (`VoxelGrid::albedo_views`,
/// `VoxelGrid::emission_views`).
pub(crate) struct DenseAttributeViews<'a> {
    /// The occupancy bits.
    pub(crate) occupancy: [vk::ImageView; 1],
    /// The fragment count (exact sums only).
    pub(crate) count: [vk::ImageView; 1],
    /// The packed running mean (`VoxelOutput::DenseRunningMean` only).
    pub(crate) running_mean: [vk::ImageView; 1],
    /// The sums as RGBA32UI texels (exact sums only; see glsl/dense_sums.glsl); the attribute
    /// is the first of each record.
    pub(crate) sums: &'a TexelView,
    /// Words per voxel of that record.
    pub(crate) sum_fields: u32,
    /// The images behind occupancy, count and running mean (`None` where the view is the
    /// placeholder's), and the buffer behind the sums.
    images: [Option<&'a Image>; 3],
    sums_buffer: &'a Buffer,
}

impl DenseAttributeViews<'_> {
    /// What a compute pass reading the attribute binds: occupancy, count and running mean
    /// (each read; a placeholder view, which nothing writes, bound without a use), then
    /// (separately, since shaders bind them later) the sums' texels.
    pub(crate) fn bound(&self) -> ([Bound<'_>; 3], Bound<'_>) {
        let views = [&self.occupancy, &self.count, &self.running_mean];
        let view = |i: usize| match self.images[i] {
            Some(image) => Bound::storage_views(image, views[i], Access::ComputeRead),
            None => Bound::unread_views(views[i]),
        };
        ([view(0), view(1), view(2)], Bound::texels(self.sums, self.sums_buffer, Access::ComputeRead))
    }
}

/// Bytes of one voxel's sums of one attribute.
const SUM_BYTES: u64 = 12;
/// Bytes of an element of the sums' texel view: an attribute's sums straddle at most two.
const SUM_TEXEL_BYTES: u64 = 16;

/// Texel-view elements of a sum buffer of `attributes` attributes over `voxels` voxels: whole
/// elements, and one spare, since a reader loads the two elements an attribute's sums may
/// straddle, also past the last voxel's.
pub(super) fn sum_texels(voxels: u64, attributes: u64) -> u64 {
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
    pub(super) fn fields(&self) -> u32 {
        3 * self.attributes.len() as u32
    }
}

/// The voxel-fragment list and the texel view the octree build reads it through.
pub(super) struct FragmentList {
    /// Dropped before the buffer it views.
    pub(super) texels: TexelView,
    pub(super) buffer: Buffer,
}

/// A fragment list of `capacity` records.
pub(super) fn fragment_list(gpu: &Arc<Gpu>, capacity: u32) -> Result<FragmentList> {
    let record_bytes = size_of::<VoxelFragment>() as u64;
    let buffer = Buffer::device_array(gpu, "voxel fragments", u64::from(capacity).max(1) * record_bytes)?;
    let texels = TexelView::new(&buffer, "voxel fragments as texels", vk::Format::R32G32B32A32_UINT, record_bytes)?;
    Ok(FragmentList { texels, buffer })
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
    pub(super) fn triangle_split(&self, scene: &GpuScene) -> Result<&TriangleSplit> {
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

    pub(super) fn material_set(&self, material: u32) -> Result<vk::DescriptorSet> {
        self.material_sets.get(material as usize).copied().ok_or_else(|| {
            Error::InvalidArgument(format!("draw uses material {material} of {}", self.material_sets.len()))
        })
    }

    pub(super) fn placeholder_view(&self) -> vk::ImageView {
        self.placeholder.as_ref().map_or(vk::ImageView::null(), |p| p.view)
    }

    pub(super) fn write_descriptors(&self, scene: &GpuScene) {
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

    pub(super) fn record_clear(&self, cmd: vk::CommandBuffer) {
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
    pub(super) fn attribute_views(&self, attribute: usize, buffer: usize) -> DenseAttributeViews<'_> {
        let or_placeholder = |image: Option<&Image>| image.map_or(self.placeholder_view(), |image| image.view);
        let sums = self.sums[buffer].as_ref().unwrap_or(&self.placeholder_sums);
        DenseAttributeViews {
            occupancy: [or_placeholder(self.occupancy.as_ref())],
            count: [or_placeholder(self.count.as_ref())],
            running_mean: [or_placeholder(self.running_means[attribute].as_ref())],
            sums: &sums.texels,
            sum_fields: sums.fields(),
            images: [self.occupancy.as_ref(), self.count.as_ref(), self.running_means[attribute].as_ref()],
            sums_buffer: &sums.buffer,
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
}

impl Drop for VoxelGrid {
    fn drop(&mut self) {
        // SAFETY: the owner guarantees no submission using the sets is pending.
        unsafe { self.gpu.device.destroy_descriptor_pool(self.pool, None) };
    }
}

pub(super) fn check_limits(gpu: &Gpu, resolution: u32, attributes: Attributes, output: VoxelOutput) -> Result<()> {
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
