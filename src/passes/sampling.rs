//! One sampling interface over both voxel structures: premultiplied albedo and opacity at any
//! point and level, filtered the same way (trilinear over the level's corner lattice), so passes
//! and benchmarks can swap the dense grid for the octree and compare them on error and time. The
//! GLSL side is `sample_voxels` in `glsl/octree_sample.glsl` (one fetch in the node's brick) and
//! `glsl/dense_sample.glsl` (8 corner fetches of the dense pyramid, quantized like the octree's
//! node values). Where the octree never subdivided a region it answers empty, while the dense
//! pyramid still blends the corner values of occupied neighbours: the two agree wherever the
//! octree has the level's node.

use std::sync::Arc;

use ash::vk;
use gpu_allocator::MemoryLocation;

use crate::error::Result;
use crate::gpu_constants::OCTREE_WORKGROUP_SIZE;
use crate::vk::pipeline::{allocate_sets, descriptor_pool, dispatch_and_wait};
use crate::vk::{Buffer, Gpu};

/// Filtered lookups in a voxel structure.
pub trait VoxelSampler {
    /// For each probe (xyz: grid position in leaf-voxel units, w: level), the premultiplied
    /// albedo and opacity there. Waits for the GPU.
    fn sample(&self, probes: &[[f32; 4]]) -> Result<Vec<[f32; 4]>>;
}

/// What a probe dispatch binds besides its probe set.
pub(crate) struct ProbePipeline<'a> {
    pub pipeline: vk::Pipeline,
    pub layout: vk::PipelineLayout,
    /// Sets bound before the probe set (which goes to index `leading_sets.len()`).
    pub leading_sets: &'a [vk::DescriptorSet],
    /// Layout of the probe set: 0 the sampled structure, 1 the probes, 2 the results.
    pub probe_set_layout: vk::DescriptorSetLayout,
    pub push: &'a [u8],
}

/// Runs one probe dispatch over `probes` against the sampled image `(view, sampler)`.
pub(crate) fn run_probes(
    gpu: &Arc<Gpu>,
    probe: ProbePipeline<'_>,
    (view, sampler): (vk::ImageView, vk::Sampler),
    probes: &[[f32; 4]],
) -> Result<Vec<[f32; 4]>> {
    let device = &gpu.device;
    let storage = vk::BufferUsageFlags::STORAGE_BUFFER;
    // The shaders' probe block starts with the probe count in a 16-byte header.
    let mut input: Vec<[f32; 4]> = vec![[f32::from_bits(probes.len() as u32), 0.0, 0.0, 0.0]];
    input.extend_from_slice(probes);
    let probe_buffer = Buffer::with_data(gpu, "voxel probes", &input, storage)?;
    let results =
        Buffer::new(gpu, "voxel probe results", (probes.len().max(1) * 16) as u64, storage, MemoryLocation::GpuToCpu)?;
    let pool = descriptor_pool(
        device,
        1,
        &[
            vk::DescriptorPoolSize { ty: vk::DescriptorType::COMBINED_IMAGE_SAMPLER, descriptor_count: 1 },
            vk::DescriptorPoolSize { ty: vk::DescriptorType::STORAGE_BUFFER, descriptor_count: 2 },
        ],
    )?;
    let outcome = (|| {
        let set = allocate_sets(device, pool, &[probe.probe_set_layout])?[0];
        let image = [vk::DescriptorImageInfo { sampler, image_view: view, image_layout: vk::ImageLayout::GENERAL }];
        let probe_info = [vk::DescriptorBufferInfo { buffer: probe_buffer.raw, offset: 0, range: vk::WHOLE_SIZE }];
        let result_info = [vk::DescriptorBufferInfo { buffer: results.raw, offset: 0, range: vk::WHOLE_SIZE }];
        let write = |binding: u32, kind: vk::DescriptorType| {
            vk::WriteDescriptorSet::default().dst_set(set).dst_binding(binding).descriptor_type(kind)
        };
        let writes = [
            write(0, vk::DescriptorType::COMBINED_IMAGE_SAMPLER).image_info(&image),
            write(1, vk::DescriptorType::STORAGE_BUFFER).buffer_info(&probe_info),
            write(2, vk::DescriptorType::STORAGE_BUFFER).buffer_info(&result_info),
        ];
        // SAFETY: the set, image, sampler and buffers are alive and match the layout.
        unsafe { device.update_descriptor_sets(&writes, &[]) };
        let mut sets = probe.leading_sets.to_vec();
        sets.push(set);
        let groups = (probes.len() as u32).div_ceil(OCTREE_WORKGROUP_SIZE);
        dispatch_and_wait(gpu, (probe.pipeline, probe.layout), &sets, probe.push, groups)?;
        let mut values: Vec<[f32; 4]> = results.read()?;
        values.truncate(probes.len());
        Ok(values)
    })();
    // SAFETY: the submission has completed (or never started).
    unsafe { device.destroy_descriptor_pool(pool, None) };
    outcome
}
