//! The dense grid's mip pyramid (glsl/dense_mips.comp): leaf values from the dense attribute
//! sums, then the 2^3 box filter up to a single texel, quantized as the octree quantizes its node
//! values, so that the dense grid and the octree answer [`VoxelSampler`] lookups alike.

use std::sync::Arc;

use ash::vk;

use crate::error::{Error, Result, VkResultExt};
use crate::passes::sampling::{ProbePipeline, VoxelSampler, run_probes};
use crate::passes::voxelize::VoxelGrid;
use crate::shaders;
use crate::vk::pipeline::{PassObjects, allocate_sets, binding, descriptor_pool};
use crate::vk::{Access, Gpu, Image, PassList, Use};

/// Twin of `DenseMipPush` in dense_mips.comp and dense_probe.comp.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct DenseMipPush {
    pub level: u32,
    pub leaf_level: u32,
    pub pad0: u32,
    pub pad1: u32,
}

/// Edge of the mip pass's 3D workgroup (local_size in dense_mips.comp).
const MIP_GROUP_EDGE: u32 = 4;

pub struct DenseMipBuilder {
    gpu: Arc<Gpu>,
    _objects: PassObjects,
    mip_set_layout: vk::DescriptorSetLayout,
    probe_set_layout: vk::DescriptorSetLayout,
    mip_layout: vk::PipelineLayout,
    probe_layout: vk::PipelineLayout,
    mip: vk::Pipeline,
    probe: vk::Pipeline,
}

/// The pyramid of one dense grid: mip m holds level leaf_level - m.
pub struct DenseMips {
    gpu: Arc<Gpu>,
    pub leaf_level: u32,
    pub image: Image,
    level_views: Vec<vk::ImageView>,
    sampler: vk::Sampler,
    pool: vk::DescriptorPool,
    /// One set per level, leaf level first.
    sets: Vec<vk::DescriptorSet>,
}

impl DenseMipBuilder {
    pub fn new(gpu: &Arc<Gpu>) -> Result<Self> {
        let compute = vk::ShaderStageFlags::COMPUTE;
        let image = vk::DescriptorType::STORAGE_IMAGE;
        let mut objects = PassObjects::new(gpu);
        let mip_set_layout = objects.set_layout(&[
            binding(0, image, 1, compute),
            binding(1, image, 1, compute),
            binding(2, image, 3, compute),
            binding(3, image, 1, compute),
            binding(4, image, 1, compute),
        ])?;
        let probe_set_layout = objects.set_layout(&[
            binding(0, vk::DescriptorType::COMBINED_IMAGE_SAMPLER, 1, compute),
            binding(1, vk::DescriptorType::STORAGE_BUFFER, 1, compute),
            binding(2, vk::DescriptorType::STORAGE_BUFFER, 1, compute),
        ])?;
        let push = size_of::<DenseMipPush>() as u32;
        let mip_layout = objects.compute_layout(&[mip_set_layout], push)?;
        let probe_layout = objects.compute_layout(&[probe_set_layout], push)?;
        let mip = objects.compute(mip_layout, shaders::DENSE_MIPS_COMP)?;
        let probe = objects.compute(probe_layout, shaders::DENSE_PROBE_COMP)?;
        Ok(Self {
            gpu: gpu.clone(),
            _objects: objects,
            mip_set_layout,
            probe_set_layout,
            mip_layout,
            probe_layout,
            mip,
            probe,
        })
    }

    /// Records the pyramid of `mips` from `voxels`, the dense grid it was created over,
    /// voxelized by an earlier pass: one pass of `list` per level.
    pub fn record(&self, list: &mut PassList<'_>, mips: &DenseMips, voxels: &VoxelGrid) -> Result<()> {
        let device = &self.gpu.device;
        for (mip, &set) in mips.sets.iter().enumerate() {
            let level = mips.leaf_level - mip as u32;
            let mut uses: Vec<Use> = voxels.images().map(|image| Use::image(image, Access::ComputeRead)).collect();
            let written = Use::image(&mips.image, Access::ComputeWrite);
            uses.push(if mip == 0 { written.discard() } else { written });
            list.pass(&format!("dense L{level}: mip"), &uses, |cmd| {
                let push = DenseMipPush { level, leaf_level: mips.leaf_level, ..Default::default() };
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
        Ok(())
    }

    /// The pyramid behind the common [`VoxelSampler`] interface.
    pub fn sampler<'a>(&'a self, mips: &'a DenseMips) -> DenseSampler<'a> {
        DenseSampler { builder: self, mips }
    }
}

impl DenseMips {
    /// A pyramid over `voxels`, a dense grid with albedo and a power-of-two resolution.
    pub fn new(gpu: &Arc<Gpu>, builder: &DenseMipBuilder, voxels: &VoxelGrid) -> Result<Self> {
        let (occupancy, count, sums) = voxels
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
        let mut mips = Self {
            gpu: gpu.clone(),
            leaf_level,
            image,
            level_views: Vec::new(),
            sampler: vk::Sampler::null(),
            pool: vk::DescriptorPool::null(),
            sets: Vec::new(),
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
        let sampler_info = vk::SamplerCreateInfo::default()
            .mag_filter(vk::Filter::LINEAR)
            .min_filter(vk::Filter::LINEAR)
            .mipmap_mode(vk::SamplerMipmapMode::NEAREST)
            .address_mode_u(vk::SamplerAddressMode::CLAMP_TO_BORDER)
            .address_mode_v(vk::SamplerAddressMode::CLAMP_TO_BORDER)
            .address_mode_w(vk::SamplerAddressMode::CLAMP_TO_BORDER)
            .border_color(vk::BorderColor::FLOAT_TRANSPARENT_BLACK)
            .max_lod(levels as f32);
        // SAFETY: valid device and create info.
        mips.sampler = unsafe { device.create_sampler(&sampler_info, None) }.vk("vkCreateSampler")?;
        mips.pool = descriptor_pool(
            device,
            levels,
            &[vk::DescriptorPoolSize { ty: vk::DescriptorType::STORAGE_IMAGE, descriptor_count: 7 * levels }],
        )?;
        mips.sets = allocate_sets(device, mips.pool, &vec![builder.mip_set_layout; levels as usize])?;
        let storage = |view| {
            [vk::DescriptorImageInfo {
                sampler: vk::Sampler::null(),
                image_view: view,
                image_layout: vk::ImageLayout::GENERAL,
            }]
        };
        let sum_infos = sums.map(|view| storage(view)[0]);
        for (mip, &set) in mips.sets.iter().enumerate() {
            // The leaf pass reads no finer level; it gets its own view there, never loaded.
            let finer = storage(mips.level_views[mip.saturating_sub(1)]);
            let coarser = storage(mips.level_views[mip]);
            let (occupancy, count) = (storage(occupancy), storage(count));
            let write = |binding: u32| {
                vk::WriteDescriptorSet::default()
                    .dst_set(set)
                    .dst_binding(binding)
                    .descriptor_type(vk::DescriptorType::STORAGE_IMAGE)
            };
            let writes = [
                write(0).image_info(&occupancy),
                write(1).image_info(&count),
                write(2).image_info(&sum_infos),
                write(3).image_info(&finer),
                write(4).image_info(&coarser),
            ];
            // SAFETY: the set and every view are alive and match the layout.
            unsafe { device.update_descriptor_sets(&writes, &[]) };
        }
        Ok(mips)
    }

    pub fn bytes(&self) -> u64 {
        self.image.bytes()
    }

    /// The pyramid's sampler: trilinear, transparent black outside the grid.
    pub fn sampler(&self) -> vk::Sampler {
        self.sampler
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
