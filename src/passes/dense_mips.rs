//! The dense grid's mip pyramid (glsl/dense_mips.comp): leaf values from the dense attribute
//! sums, then the 2^3 box filter up to a single texel, quantized as the octree quantizes its node
//! values, so that the dense grid and the octree answer [`VoxelSampler`] lookups alike.

use std::sync::Arc;

use ash::vk;

use crate::error::{Error, Result, VkResultExt};
use crate::gpu_constants::{LOBED_FACES, OPACITY_AXES};
use crate::passes::radiance_push::RadiancePush;
use crate::passes::sampling::{ProbePipeline, VoxelSampler, run_probes};
use crate::passes::voxelize::VoxelGrid;
use crate::shaders;
use crate::vk::pipeline::{
    Bound, Groups, LazyPipelines, PassObjects, allocate_sets, bind, binding, compute_bindings, descriptor_pool,
    dispatch, sampler, specialized_compute_pipeline,
};
use crate::vk::{Access, Gpu, Image, PassList, Use};

/// Twin of `DenseMipPush` in dense_mips.comp and dense_probe.comp.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct DenseMipPush {
    /// The level a pass writes.
    pub level: u32,
    /// log2 of the grid resolution.
    pub leaf_level: u32,
    /// 1 when the grid's albedo is a packed running mean (`VoxelOutput::DenseRunningMean`).
    pub running_mean: u32,
    /// Words per voxel of the albedo's sum record (see `SumWords` in passes::voxelize).
    pub sum_fields: u32,
}

/// Edge of the mip pass's 3D workgroup (local_size in dense_mips.comp).
const MIP_GROUP_EDGE: u32 = 4;

/// Builds the dense grid's pyramid and directional opacity from its voxel images and sums.
pub struct DenseMipBuilder {
    gpu: Arc<Gpu>,
    _objects: PassObjects,
    mip_set_layout: vk::DescriptorSetLayout,
    probe_set_layout: vk::DescriptorSetLayout,
    mip_layout: vk::PipelineLayout,
    probe_layout: vk::PipelineLayout,
    opacity_layout: vk::PipelineLayout,
    mip: vk::Pipeline,
    probe: vk::Pipeline,
    /// Per axis and source (specialization constants), compiled on first use.
    opacity: LazyPipelines<OpacityPass>,
    lattice: LatticeFill,
}

/// The passes that fill dense lattice atlases (glsl/dense_lattice_*.comp), a pipeline per
/// source, face count, face and kind of level below (leaves or cells; specialization
/// constants), compiled on first use.
pub struct LatticeFill {
    gpu: Arc<Gpu>,
    _objects: PassObjects,
    layout: vk::PipelineLayout,
    pipelines: LazyPipelines<LatticeFace>,
}

/// The specialization of a lattice pipeline: what it filters from, face `face` of `faces`, and
/// whether the level below is the leaves (the finest lattice level) or a level of the cells.
#[derive(Clone, Copy, PartialEq, Eq, Hash)]
struct LatticeFace {
    radiance: bool,
    faces: u32,
    face: u32,
    from_leaves: bool,
    edge: GridEdge,
}

/// What lies beyond a dense grid's boundary, as its lattice's filter sees it at the lattice
/// points on the boundary (see [`crate::passes::radiance`], "The grid's edge").
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum GridEdge {
    /// The scene's bounds (the static grid): nothing a cone inside can reach. A point on the
    /// boundary filters the cells inside the grid alone along every axis but its face's.
    SceneBounds,
    /// Other space, empty (a dynamic objects' region inside the scene).
    Open,
}

/// What the finest level of a dense lattice is filtered from.
#[derive(Clone, Copy)]
pub enum LatticeSource<'a> {
    /// The occupancy bits (directional opacity).
    Occupancy(&'a Image),
    /// The radiance leaves, and their lit-side lobes where the lattice keeps them (its lobe
    /// face, [`crate::gpu_constants::LOBE_FACE`]).
    Radiance(&'a Image, Option<&'a Image>),
}

/// Twin of `DenseOpacityPush` in dense_opacity.comp (the axis and the source are the
/// pipeline's specialization constants).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct DenseOpacityPush {
    /// The level a pass writes.
    pub level: u32,
    /// log2 of the grid resolution.
    pub leaf_level: u32,
}

/// The specialization of a directional-opacity pipeline: the axis it filters along and whether
/// the level below is the leaves (the occupancy bits) or the axis's finer mip.
#[derive(Clone, Copy, PartialEq, Eq, Hash)]
struct OpacityPass {
    axis: u32,
    from_leaves: bool,
}

/// The pyramid of one dense grid: mip m holds level leaf_level - m; and its directional opacity.
pub struct DenseMips {
    gpu: Arc<Gpu>,
    /// log2 of the grid resolution.
    pub leaf_level: u32,
    /// Premultiplied albedo and opacity (RGBA8), mip m holding level leaf_level − m.
    pub image: Image,
    /// Per axis, the opacity a ray travelling along it sees (R8), from level leaf_level - 1 up.
    pub opacity: FacePyramids,
    /// The directional opacity's lattice atlas, one face per axis, which cone tracing samples.
    pub opacity_lattice: DenseLattice,
    level_views: Vec<vk::ImageView>,
    sampler: vk::Sampler,
    lattice_sampler: vk::Sampler,
    pool: vk::DescriptorPool,
    /// One set per level, leaf level first.
    sets: Vec<vk::DescriptorSet>,
    /// Words per voxel of the grid's albedo sum record.
    sum_fields: u32,
}

/// The lattice atlas of a dense grid (glsl/dense_lattice.glsl): for every level below the
/// leaves and every face, the filtered values at the corners of the level's lattice, in one 3D
/// image, so that a lookup is one trilinear fetch as in an octree brick.
pub struct DenseLattice {
    /// The atlas: every level's corner lattice for every face.
    pub image: Image,
    /// Directions per value: 6 (anisotropic) or 1 (isotropic).
    pub faces: u32,
    /// log2 of the grid resolution.
    pub leaf_level: u32,
    /// What lies beyond the grid's boundary.
    pub edge: GridEdge,
}

impl DenseLattice {
    /// Allocates storage for a grid of `resolution`³ with `faces` directions, beyond whose
    /// boundary lies `edge`.
    pub fn new(
        gpu: &Arc<Gpu>,
        name: &str,
        resolution: u32,
        format: vk::Format,
        faces: u32,
        edge: GridEdge,
    ) -> Result<Self> {
        if !resolution.is_power_of_two() || resolution < 2 {
            return Err(Error::InvalidArgument(format!(
                "a lattice atlas needs a power-of-two resolution of at least 2, not {resolution}"
            )));
        }
        let leaf_level = resolution.trailing_zeros();
        // Face f of level L: x from f (n + 1), z from 2^(L+1) - 2 + L; levels 0 .. leaf - 1.
        let extent = vk::Extent3D {
            width: faces * (resolution + 1),
            height: resolution + 1,
            depth: 2 * resolution - 2 + leaf_level,
        };
        // The atlas between the levels' lattices is never written; filtered fetches at a
        // lattice's edge reach it.
        let image = Image::zeroed_volume(
            gpu,
            name,
            extent,
            format,
            "dense lattice atlas side in texels",
            "maxImageDimension3D of the device (faces side by side, levels stacked)",
        )?;
        Ok(Self { image, faces, leaf_level, edge })
    }

    /// GPU memory it holds.
    pub fn bytes(&self) -> u64 {
        self.image.bytes()
    }

    /// Points along each axis of level `level`'s lattice.
    pub fn points(level: u32) -> u32 {
        (1 << (level + 1)) + 1
    }
}

/// One 3D pyramid per face of a dense grid, from level leaf_level - 1 (half the grid's
/// resolution) up, each level with its own storage view: directional opacity and anisotropic
/// radiance above the (isotropic) leaves.
pub struct FacePyramids {
    gpu: Arc<Gpu>,
    /// log2 of the grid resolution.
    pub leaf_level: u32,
    /// One pyramid image per face.
    pub images: Vec<Image>,
    /// Per face, one view per mip level.
    views: Vec<Vec<vk::ImageView>>,
}

impl FacePyramids {
    /// Allocates storage for a grid of `resolution`³ with `faces` directions.
    pub fn new(gpu: &Arc<Gpu>, name: &str, resolution: u32, format: vk::Format, faces: u32) -> Result<Self> {
        if !resolution.is_power_of_two() || resolution < 2 {
            return Err(Error::InvalidArgument(format!(
                "face pyramids need a power-of-two resolution of at least 2, not {resolution}"
            )));
        }
        let leaf_level = resolution.trailing_zeros();
        let mut pyramids = Self { gpu: gpu.clone(), leaf_level, images: Vec::new(), views: Vec::new() };
        let usage = vk::ImageUsageFlags::STORAGE | vk::ImageUsageFlags::SAMPLED | vk::ImageUsageFlags::TRANSFER_SRC;
        let side = resolution / 2;
        for face in 0..faces {
            let extent = vk::Extent3D { width: side, height: side, depth: side };
            let image = Image::new(
                gpu,
                &format!("{name} face {face}"),
                vk::ImageType::TYPE_3D,
                extent,
                format,
                leaf_level,
                usage,
            )?;
            let mut views = Vec::with_capacity(leaf_level as usize);
            for mip in 0..leaf_level {
                let info = vk::ImageViewCreateInfo::default()
                    .image(image.raw)
                    .view_type(vk::ImageViewType::TYPE_3D)
                    .format(format)
                    .subresource_range(crate::vk::color_range(1).base_mip_level(mip));
                // SAFETY: the image is alive and has this mip level.
                views.push(unsafe { gpu.device.create_image_view(&info, None) }.vk("vkCreateImageView")?);
            }
            pyramids.views.push(views);
            pyramids.images.push(image);
        }
        Ok(pyramids)
    }

    /// The storage view of `level` (below the leaf level) of face `face`.
    pub fn level_view(&self, face: u32, level: u32) -> vk::ImageView {
        self.views[face as usize][(self.leaf_level - 1 - level) as usize]
    }

    /// Directions per value: 6 (anisotropic) or 1 (isotropic).
    pub fn faces(&self) -> u32 {
        self.images.len() as u32
    }

    /// GPU memory it holds.
    pub fn bytes(&self) -> u64 {
        self.images.iter().map(Image::bytes).sum()
    }
}

impl Drop for FacePyramids {
    fn drop(&mut self) {
        // SAFETY: the owner guarantees the GPU is done with the views.
        unsafe {
            for &view in self.views.iter().flatten() {
                self.gpu.device.destroy_image_view(view, None);
            }
        }
    }
}

impl DenseMipBuilder {
    /// Compiles the pass's pipelines from the embedded SPIR-V.
    pub fn new(gpu: &Arc<Gpu>) -> Result<Self> {
        let compute = vk::ShaderStageFlags::COMPUTE;
        let image = vk::DescriptorType::STORAGE_IMAGE;
        let mut objects = PassObjects::new(gpu);
        let mip_set_layout = objects.set_layout(&[
            binding(0, image, 1, compute),
            binding(1, image, 1, compute),
            binding(2, image, 1, compute),
            binding(3, image, 1, compute),
            binding(4, image, 1, compute),
            binding(5, vk::DescriptorType::STORAGE_TEXEL_BUFFER, 1, compute),
        ])?;
        let probe_set_layout = objects.set_layout(&compute_bindings(&[
            vk::DescriptorType::COMBINED_IMAGE_SAMPLER,
            vk::DescriptorType::STORAGE_BUFFER,
            vk::DescriptorType::STORAGE_BUFFER,
        ]))?;
        let push = size_of::<DenseMipPush>() as u32;
        let mip_layout = objects.compute_layout(&[mip_set_layout], push)?;
        let probe_layout = objects.compute_layout(&[probe_set_layout], push)?;
        let mip = objects.compute(mip_layout, shaders::DENSE_MIPS_COMP)?;
        let probe = objects.compute(probe_layout, shaders::DENSE_PROBE_COMP)?;
        let opacity_set = objects.push_set_layout(&[
            binding(0, image, 1, compute),
            binding(1, image, 1, compute),
            binding(2, image, 1, compute),
        ])?;
        let opacity_layout = objects.compute_layout(&[opacity_set], size_of::<DenseOpacityPush>() as u32)?;
        Ok(Self {
            gpu: gpu.clone(),
            _objects: objects,
            mip_set_layout,
            probe_set_layout,
            mip_layout,
            probe_layout,
            opacity_layout,
            mip,
            probe,
            opacity: LazyPipelines::new(gpu),
            lattice: LatticeFill::new(gpu)?,
        })
    }

    /// Records the pyramid of `mips` from `voxels`, the dense grid it was created over,
    /// voxelized by an earlier pass: one pass of `list` per level.
    pub fn record(&self, list: &mut PassList<'_>, mips: &DenseMips, voxels: &VoxelGrid) -> Result<()> {
        let device = &self.gpu.device;
        for (mip, &set) in mips.sets.iter().enumerate() {
            let level = mips.leaf_level - mip as u32;
            let mut uses: Vec<Use> = voxels.dense_uses(Access::ComputeRead).collect();
            let written = Use::image(&mips.image, Access::ComputeWrite);
            uses.push(if mip == 0 { written.discard() } else { written });
            list.pass(&format!("dense L{level}: mip"), &uses, |cmd| {
                let push = DenseMipPush {
                    level,
                    leaf_level: mips.leaf_level,
                    running_mean: u32::from(voxels.running_mean()),
                    sum_fields: mips.sum_fields,
                };
                let groups = (1u32 << level).div_ceil(MIP_GROUP_EDGE);
                // SAFETY: the set matches the layout; every view it names is in GENERAL layout.
                unsafe {
                    device.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::COMPUTE, self.mip);
                    device.cmd_bind_descriptor_sets(
                        cmd,
                        vk::PipelineBindPoint::COMPUTE,
                        self.mip_layout,
                        0,
                        &[set],
                        &[],
                    );
                    device.cmd_push_constants(
                        cmd,
                        self.mip_layout,
                        vk::ShaderStageFlags::COMPUTE,
                        0,
                        bytemuck::bytes_of(&push),
                    );
                    device.cmd_dispatch(cmd, groups, groups, groups);
                }
                Ok(())
            })?;
        }
        self.record_opacity(list, mips, voxels)
    }

    /// The directional opacity pyramids, per level from the leaves up, per axis.
    fn record_opacity(&self, list: &mut PassList<'_>, mips: &DenseMips, voxels: &VoxelGrid) -> Result<()> {
        let occupancy = voxels
            .occupancy_image()
            .ok_or_else(|| Error::InvalidArgument("the dense mips need a dense voxel grid".into()))?;
        for level in (0..mips.leaf_level).rev() {
            for axis in 0..mips.opacity.faces() {
                let pyramid = &mips.opacity.images[axis as usize];
                let first = level + 1 == mips.leaf_level;
                let (occupancy_view, finer, coarser) = (
                    [occupancy.view],
                    [mips.opacity.level_view(axis, if first { level } else { level + 1 })],
                    [mips.opacity.level_view(axis, level)],
                );
                let written = Bound::storage_views(pyramid, &coarser, Access::ComputeWrite);
                // The finer level is the pyramid's own (written by the pass before); above the
                // leaves the shader reads the occupancy instead and the binding holds any view.
                let (uses, descriptors) = bind(&[
                    Bound::storage_views(occupancy, &occupancy_view, Access::ComputeRead),
                    if first {
                        Bound::unread_views(&finer)
                    } else {
                        Bound::storage_views(pyramid, &finer, Access::ComputeWrite)
                    },
                    if first { written.discard() } else { written },
                ]);
                let key = OpacityPass { axis, from_leaves: first };
                let pipeline = self.opacity.get(key, || {
                    let constants = [key.axis, u32::from(key.from_leaves)];
                    specialized_compute_pipeline(
                        &self.gpu,
                        self.opacity_layout,
                        shaders::DENSE_OPACITY_COMP,
                        &constants,
                    )
                })?;
                list.pass(&format!("dense L{level}: opacity axis {axis}"), &uses, |cmd| {
                    let push = DenseOpacityPush { level, leaf_level: mips.leaf_level };
                    let edge = (1u32 << level).div_ceil(MIP_GROUP_EDGE);
                    dispatch(
                        &self.gpu,
                        cmd,
                        (pipeline, self.opacity_layout),
                        &descriptors,
                        bytemuck::bytes_of(&push),
                        Groups::Direct([edge; 3]),
                    );
                    Ok(())
                })?;
            }
        }
        self.lattice.record(list, LatticeSource::Occupancy(occupancy), &mips.opacity, &mips.opacity_lattice)
    }

    /// The pyramid behind the common [`VoxelSampler`] interface.
    pub fn sampler<'a>(&'a self, mips: &'a DenseMips) -> DenseSampler<'a> {
        DenseSampler { builder: self, mips }
    }
}

impl LatticeFill {
    /// Compiles the pass's pipelines from the embedded SPIR-V.
    pub fn new(gpu: &Arc<Gpu>) -> Result<Self> {
        let compute = vk::ShaderStageFlags::COMPUTE;
        let image = vk::DescriptorType::STORAGE_IMAGE;
        let mut objects = PassObjects::new(gpu);
        let set = objects.push_set_layout(&[
            binding(0, image, 1, compute),
            binding(1, image, 1, compute),
            binding(2, image, 1, compute),
            binding(3, image, 1, compute),
        ])?;
        let layout = objects.compute_layout(&[set], size_of::<RadiancePush>() as u32)?;
        Ok(Self { gpu: gpu.clone(), _objects: objects, layout, pipelines: LazyPipelines::new(gpu) })
    }

    fn pipeline(&self, key: LatticeFace) -> Result<vk::Pipeline> {
        self.pipelines.get(key, || {
            let spirv =
                if key.radiance { shaders::DENSE_LATTICE_RADIANCE_COMP } else { shaders::DENSE_LATTICE_OPACITY_COMP };
            let constants =
                [key.faces, key.face, u32::from(key.from_leaves), u32::from(key.edge == GridEdge::SceneBounds)];
            specialized_compute_pipeline(&self.gpu, self.layout, spirv, &constants)
        })
    }

    /// Fills every level and face of `lattice` from `cells` (a cell pyramid per face) and the
    /// leaves below them.
    pub fn record(
        &self,
        list: &mut PassList<'_>,
        leaves: LatticeSource<'_>,
        cells: &FacePyramids,
        lattice: &DenseLattice,
    ) -> Result<()> {
        let (leaf_image, lobes, radiance) = match leaves {
            LatticeSource::Occupancy(image) => (image, None, false),
            LatticeSource::Radiance(image, lobes) => (image, lobes, true),
        };
        if lobes.is_some() != (lattice.faces == LOBED_FACES) {
            return Err(Error::InvalidArgument(format!(
                "a lattice of {} faces filled with{} lobes: the lobe face needs them, and only it",
                lattice.faces,
                if lobes.is_some() { "" } else { "out" }
            )));
        }
        for level in (0..lattice.leaf_level).rev() {
            for face in 0..lattice.faces {
                let from_leaves = level + 1 == lattice.leaf_level;
                let pipeline = self.pipeline(LatticeFace {
                    radiance,
                    faces: lattice.faces,
                    face,
                    from_leaves,
                    edge: lattice.edge,
                })?;
                let written = Bound::storage_image(&lattice.image, Access::ComputeWrite);
                let written = if from_leaves && face == 0 { written.discard() } else { written };
                // Above the leaves the pass reads the leaves and no cells (the binding holds any
                // view); higher up the cells of the level below and no leaves.
                let cell_view = if from_leaves {
                    [cells.level_view(face.min(cells.faces() - 1), level)]
                } else {
                    [cells.level_view(face, level + 1)]
                };
                let leaf_view = [leaf_image.view];
                let (leaves, cell_level) = if from_leaves {
                    (Bound::storage_views(leaf_image, &leaf_view, Access::ComputeRead), Bound::unread_views(&cell_view))
                } else {
                    let cell_image = &cells.images[face as usize];
                    (Bound::unread_views(&leaf_view), Bound::storage_views(cell_image, &cell_view, Access::ComputeRead))
                };
                // The leaves' lobes, which the lobe face above the leaves reads and every radiance
                // pass's shader names (the binding holds the leaves' view where there are none).
                let lobe_view = [lobes.map_or(leaf_image.view, |l| l.view)];
                let lobe_binding = match lobes {
                    Some(lobes) => Bound::storage_views(lobes, &lobe_view, Access::ComputeRead),
                    None => Bound::unread_views(&lobe_view),
                };
                let (uses, descriptors) = bind(&[leaves, cell_level, written, lobe_binding]);
                list.pass(&format!("dense L{level}: lattice face {face}"), &uses, |cmd| {
                    let push = RadiancePush {
                        level,
                        leaf_level: lattice.leaf_level,
                        faces: lattice.faces,
                        face,
                        ..Default::default()
                    };
                    let edge = DenseLattice::points(level).div_ceil(MIP_GROUP_EDGE);
                    let groups = Groups::Direct([edge; 3]);
                    dispatch(&self.gpu, cmd, (pipeline, self.layout), &descriptors, bytemuck::bytes_of(&push), groups);
                    Ok(())
                })?;
            }
        }
        Ok(())
    }
}

impl DenseMips {
    /// A pyramid over `voxels`, a dense grid with albedo and a power-of-two resolution, beyond
    /// whose boundary lies `edge`.
    pub fn new(gpu: &Arc<Gpu>, builder: &DenseMipBuilder, voxels: &VoxelGrid, edge: GridEdge) -> Result<Self> {
        let albedo = voxels
            .albedo_views()
            .ok_or_else(|| Error::InvalidArgument("the dense mips need a dense grid with albedo".into()))?;
        let n = voxels.grid.resolution;
        if !n.is_power_of_two() {
            return Err(Error::InvalidArgument(format!("the dense mips need a power-of-two resolution, not {n}")));
        }
        let leaf_level = n.trailing_zeros();
        let levels = leaf_level + 1;
        let image = Image::new(
            gpu,
            "dense mips",
            vk::ImageType::TYPE_3D,
            vk::Extent3D { width: n, height: n, depth: n },
            vk::Format::R8G8B8A8_UNORM,
            levels,
            vk::ImageUsageFlags::STORAGE | vk::ImageUsageFlags::SAMPLED,
        )?;
        let device = &gpu.device;
        let opacity = FacePyramids::new(gpu, "dense opacity", n, vk::Format::R8_UNORM, OPACITY_AXES)?;
        let opacity_lattice =
            DenseLattice::new(gpu, "dense opacity lattice", n, vk::Format::R8_UNORM, OPACITY_AXES, edge)?;
        let mut mips = Self {
            gpu: gpu.clone(),
            leaf_level,
            image,
            opacity,
            opacity_lattice,
            level_views: Vec::new(),
            sampler: vk::Sampler::null(),
            lattice_sampler: vk::Sampler::null(),
            pool: vk::DescriptorPool::null(),
            sets: Vec::new(),
            sum_fields: albedo.sum_fields,
        };
        for mip in 0..levels {
            let info = vk::ImageViewCreateInfo::default()
                .image(mips.image.raw)
                .view_type(vk::ImageViewType::TYPE_3D)
                .format(vk::Format::R8G8B8A8_UNORM)
                .subresource_range(crate::vk::color_range(1).base_mip_level(mip));
            // SAFETY: the image is alive and has this mip level.
            mips.level_views.push(unsafe { device.create_image_view(&info, None) }.vk("vkCreateImageView")?);
        }
        mips.sampler = sampler(gpu, vk::Filter::LINEAR, vk::SamplerAddressMode::CLAMP_TO_BORDER, levels as f32, None)?;
        mips.lattice_sampler = sampler(gpu, vk::Filter::LINEAR, vk::SamplerAddressMode::CLAMP_TO_EDGE, 0.0, None)?;
        mips.pool = descriptor_pool(
            device,
            levels,
            &[
                vk::DescriptorPoolSize { ty: vk::DescriptorType::STORAGE_IMAGE, descriptor_count: 5 * levels },
                vk::DescriptorPoolSize { ty: vk::DescriptorType::STORAGE_TEXEL_BUFFER, descriptor_count: levels },
            ],
        )?;
        mips.sets = allocate_sets(device, mips.pool, &vec![builder.mip_set_layout; levels as usize])?;
        let storage = |view| {
            [vk::DescriptorImageInfo {
                sampler: vk::Sampler::null(),
                image_view: view,
                image_layout: vk::ImageLayout::GENERAL,
            }]
        };
        let sums = [albedo.sums.raw];
        for (mip, &set) in mips.sets.iter().enumerate() {
            // The leaf pass reads no finer level; it gets its own view there, never loaded.
            let finer = storage(mips.level_views[mip.saturating_sub(1)]);
            let coarser = storage(mips.level_views[mip]);
            let (occupancy, count, running_mean) =
                (storage(albedo.occupancy[0]), storage(albedo.count[0]), storage(albedo.running_mean[0]));
            let write = |binding: u32| {
                vk::WriteDescriptorSet::default()
                    .dst_set(set)
                    .dst_binding(binding)
                    .descriptor_type(vk::DescriptorType::STORAGE_IMAGE)
            };
            let writes = [
                write(0).image_info(&occupancy),
                write(1).image_info(&count),
                write(2).image_info(&running_mean),
                write(3).image_info(&finer),
                write(4).image_info(&coarser),
                write(5).descriptor_type(vk::DescriptorType::STORAGE_TEXEL_BUFFER).texel_buffer_view(&sums),
            ];
            // SAFETY: the set and every view are alive and match the layout.
            unsafe { device.update_descriptor_sets(&writes, &[]) };
        }
        Ok(mips)
    }

    /// GPU memory it holds.
    pub fn bytes(&self) -> u64 {
        self.image.bytes() + self.opacity.bytes() + self.opacity_lattice.bytes()
    }

    /// The pyramid's sampler: trilinear, transparent black outside the grid.
    pub fn sampler(&self) -> vk::Sampler {
        self.sampler
    }

    /// The lattice atlas's sampler: trilinear, clamped (lookups stay inside one lattice).
    pub fn lattice_sampler(&self) -> vk::Sampler {
        self.lattice_sampler
    }
}

impl Drop for DenseMips {
    fn drop(&mut self) {
        // SAFETY: the owner guarantees no submission using these is pending; null handles
        // (creation failed half-way) are ignored.
        unsafe {
            let device = &self.gpu.device;
            device.destroy_descriptor_pool(self.pool, None);
            device.destroy_sampler(self.sampler, None);
            device.destroy_sampler(self.lattice_sampler, None);
            for &view in &self.level_views {
                device.destroy_image_view(view, None);
            }
        }
    }
}

/// [`VoxelSampler`] over a dense grid's pyramid.
pub struct DenseSampler<'a> {
    builder: &'a DenseMipBuilder,
    mips: &'a DenseMips,
}

impl VoxelSampler for DenseSampler<'_> {
    fn sample(&self, probes: &[[f32; 4]]) -> Result<Vec<[f32; 4]>> {
        let push = DenseMipPush { leaf_level: self.mips.leaf_level, ..Default::default() };
        let probe = ProbePipeline {
            pipeline: self.builder.probe,
            layout: self.builder.probe_layout,
            leading_sets: &[],
            probe_set_layout: self.builder.probe_set_layout,
            push: bytemuck::bytes_of(&push),
        };
        run_probes(&self.builder.gpu, probe, (self.mips.image.view, self.mips.sampler), probes)
    }
}
