//! Direct light (`glsl/direct_light.comp`): at every G-buffer pixel, Lambertian ρ/π · E from
//! every light, shadowed by 2×2 hardware PCF on the light-view depth maps. The bias is a normal
//! offset alone: the receiver moves `SHADOW_NORMAL_OFFSET_TEXELS` = 1.5 shadow texels (the
//! texel's world size at the receiver's depth) along its normal before the lookup; no depth bias.

use std::sync::Arc;

use ash::vk;

use crate::error::Result;
use crate::gpu_constants::PIXEL_GROUP_EDGE;
use crate::passes::gbuffer::GBuffer;
use crate::passes::light_view::LightBuffers;
use crate::shaders;
use crate::vk::pipeline::{Bound, Groups, PassObjects, bind, compute_bindings, dispatch};
use crate::vk::{Buffer, Gpu, Image, PassList};

/// Shades every G-buffer pixel with every light, shadowed by the shadow maps (2×2 PCF).
pub struct DirectLightPass {
    gpu: Arc<Gpu>,
    _objects: PassObjects,
    layout: vk::PipelineLayout,
    pipeline: vk::Pipeline,
}

impl DirectLightPass {
    /// Compiles the pass's pipelines from the embedded SPIR-V.
    pub fn new(gpu: &Arc<Gpu>) -> Result<Self> {
        let mut objects = PassObjects::new(gpu);
        let sampled = vk::DescriptorType::COMBINED_IMAGE_SAMPLER;
        let (uniform, image) = (vk::DescriptorType::UNIFORM_BUFFER, vk::DescriptorType::STORAGE_IMAGE);
        let set_layout = objects.push_set_layout(&compute_bindings(&[
            uniform, uniform, uniform, sampled, sampled, sampled, sampled, image,
        ]))?;
        let layout = objects.compute_layout(&[set_layout], 0)?;
        let pipeline = objects.compute(layout, shaders::DIRECT_LIGHT_COMP)?;
        Ok(Self { gpu: gpu.clone(), _objects: objects, layout, pipeline })
    }

    /// Records the direct light of `gbuffer` into `output` (RGBA32F).
    pub fn record(
        &self,
        list: &mut PassList<'_>,
        frame: &Buffer,
        lights: LightBuffers<'_>,
        gbuffer: &GBuffer,
        output: &Image,
    ) -> Result<()> {
        let nearest = gbuffer.sampler();
        let (uses, descriptors) = bind(&[
            Bound::host_uniform(frame),
            Bound::host_uniform(lights.lights),
            Bound::host_uniform(lights.views),
            Bound::sampled(&gbuffer.depth, nearest),
            Bound::sampled(&gbuffer.normal, nearest),
            Bound::sampled(&gbuffer.base, nearest),
            Bound::sampled(&lights.maps.depth, lights.maps.shadow_sampler()),
            Bound::storage_overwritten(output),
        ]);
        let uses = [uses, gbuffer.hand_back_uses()].concat();
        list.pass("direct light", &uses, |cmd| {
            let groups = Groups::covering(gbuffer.width, gbuffer.height, PIXEL_GROUP_EDGE);
            dispatch(&self.gpu, cmd, (self.pipeline, self.layout), &descriptors, &[], groups);
            Ok(())
        })
    }
}
