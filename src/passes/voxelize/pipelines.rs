//! The voxelizer's layouts and its cache of pipelines, compiled per shader and grid
//! specialization the first time a grid needs them.

use std::sync::Arc;

use ash::vk;

use super::types::*;
use crate::error::Result;
use crate::vk::Gpu;
use crate::vk::pipeline::{LazyPipelines, binding, descriptor_set_layout, pipeline_layout};

/// What a grid's pipelines are specialized for: the specialization constants of every
/// voxelization shader (`VOXELIZE_MODE`, `VOXELIZE_ATTRIBUTES`, `VOXELIZE_OUTPUT` in
/// glsl/voxelize_common.glsl). llvmpipe runs both sides of every branch, so tested at run time
/// these cost every column the code of every output; as constants, the compiler keeps only the
/// grid's own.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(super) struct Specialization {
    /// `MODE_CONSERVATIVE` or `MODE_THIN`.
    pub(super) mode: u32,
    /// `ATTRIBUTE_*` bits.
    pub(super) attribute_flags: u32,
    /// `OUTPUT_*`.
    pub(super) output_kind: u32,
}

impl Specialization {
    /// Constants 0, 1, 2 in the shaders' order.
    pub(super) fn constants(self) -> [u32; 3] {
        [self.mode, self.attribute_flags, self.output_kind]
    }
}

/// The voxelization shaders, each compiled per [`Specialization`] the first time a grid needs
/// it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(super) enum Shader {
    /// The geometry-shader path (glsl/voxelize.{vert,geom,frag}).
    Raster,
    /// glsl/voxelize.comp.
    Compute,
    /// glsl/voxelize_shared.comp.
    Shared,
    /// glsl/triangle_split.comp.
    Split,
}

/// The voxelization pipeline. Create once per device; record for any scene and grid.
pub struct Voxelizer {
    pub(super) gpu: Arc<Gpu>,
    pub(super) layout: vk::PipelineLayout,
    pub(super) compute_layout: vk::PipelineLayout,
    /// Every pipeline compiled so far, by shader and specialization.
    pub(super) pipelines: LazyPipelines<(Shader, Specialization)>,
    pub(super) grid_set_layout: vk::DescriptorSetLayout,
    pub(super) material_set_layout: vk::DescriptorSetLayout,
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
