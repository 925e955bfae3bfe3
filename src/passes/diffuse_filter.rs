//! The diffuse filter (`glsl/diffuse_filter.comp`): with interleaved cones
//! ([`crate::gi::RenderSettings::interleaved_cones`]) each pixel of an `INTERLEAVE_EDGE`²
//! tile traces its own stratified copy of the cone layout, and this pass averages AO and
//! indirect light over a window one pixel wider than the tile, its end rows and columns at half
//! weight, so that every copy weighs the same: a few cones per pixel then act like
//! `INTERLEAVED_LAYOUTS` times as many. A neighbour counts only where it shows the same
//! surface: less the farther it lies off the pixel's tangent plane (none beyond
//! `FILTER_PLANE_TOLERANCE` voxels) and the more its normal turns (cos^`FILTER_NORMAL_POWER`),
//! so light does not bleed across silhouettes and creases; where neighbours drop out, what is
//! left of the tile's pattern shows.

use std::sync::Arc;

use ash::vk;

use crate::error::Result;
use crate::gpu_constants::PIXEL_GROUP_EDGE;
use crate::passes::gbuffer::GBuffer;
use crate::shaders;
use crate::vk::pipeline::{Bound, Groups, PassObjects, bind, compute_bindings, dispatch};
use crate::vk::{Buffer, Gpu, Image, PassList};

/// Averages the interleaved cone copies of each tile back together. Create once per device.
pub struct DiffuseFilterPass {
    gpu: Arc<Gpu>,
    _objects: PassObjects,
    layout: vk::PipelineLayout,
    pipeline: vk::Pipeline,
}

impl DiffuseFilterPass {
    /// Compiles the pass's pipeline from the embedded SPIR-V.
    pub fn new(gpu: &Arc<Gpu>) -> Result<Self> {
        let sampled = vk::DescriptorType::COMBINED_IMAGE_SAMPLER;
        let storage = vk::DescriptorType::STORAGE_IMAGE;
        let mut objects = PassObjects::new(gpu);
        let set_layout = objects.push_set_layout(&compute_bindings(&[
            vk::DescriptorType::UNIFORM_BUFFER,
            sampled,
            sampled,
            storage,
            storage,
        ]))?;
        let layout = objects.compute_layout(&[set_layout], 0)?;
        let pipeline = objects.compute(layout, shaders::DIFFUSE_FILTER_COMP)?;
        Ok(Self { gpu: gpu.clone(), _objects: objects, layout, pipeline })
    }

    /// Records the filter of `interleaved` (the cones' RGBA32F image: rgb indirect, a AO) into
    /// `output`.
    pub fn record(
        &self,
        list: &mut PassList<'_>,
        frame: &Buffer,
        gbuffer: &GBuffer,
        interleaved: &Image,
        output: &Image,
    ) -> Result<()> {
        let nearest = gbuffer.sampler();
        let (uses, descriptors) = bind(&[
            Bound::host_uniform(frame),
            Bound::sampled(&gbuffer.depth, nearest),
            Bound::sampled(&gbuffer.normal, nearest),
            Bound::storage_read(interleaved),
            Bound::storage_overwritten(output),
        ]);
        list.pass("diffuse filter", &uses, |cmd| {
            let groups = Groups::covering(gbuffer.width, gbuffer.height, PIXEL_GROUP_EDGE);
            dispatch(&self.gpu, cmd, (self.pipeline, self.layout), &descriptors, &[], groups);
            Ok(())
        })
    }
}
