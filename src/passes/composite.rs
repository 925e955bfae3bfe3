//! The composite (`glsl/composite.comp`): direct + AO × indirect + specular + emission (AO
//! darkens only the indirect, ambient term), × 2^exposure, tone-mapped with the ACES fit of
//! Narkowicz (2015) and sRGB-encoded into the 8-bit display image; the linear image (RGBA32F,
//! NaN where no geometry) holds the requested output untone-mapped. See the shader for the
//! visualisations of AO, normals and depth. Where no geometry is seen the display image of the
//! final output shows the sky, if the frame gathers one (the linear output stays NaN there).

use std::sync::Arc;

use ash::vk;

use crate::error::Result;
use crate::gpu_constants::PIXEL_GROUP_EDGE;
use crate::passes::gbuffer::GBuffer;
use crate::passes::sky::SkyTexture;
use crate::scene::Sky;
use crate::shaders;
use crate::vk::pipeline::{Bound, Groups, PassObjects, bind, compute_bindings, dispatch};
use crate::vk::{Buffer, Gpu, Image, PassList};

/// Combines direct light, AO × indirect, specular and emission, applies exposure and tone mapping,
/// and writes the linear output and the display image.
pub struct CompositePass {
    gpu: Arc<Gpu>,
    _objects: PassObjects,
    layout: vk::PipelineLayout,
    pipeline: vk::Pipeline,
    /// Bound where the frame gathers no sky (the shader then reads none).
    no_sky: SkyTexture,
}

/// The lit inputs of the composite; each is a placeholder (of defined contents) when the frame
/// did not compute it.
#[derive(Clone, Copy)]
pub struct CompositeInputs<'a> {
    /// Direct diffuse radiance.
    pub direct: &'a Image,
    /// rgb indirect diffuse, a AO.
    pub diffuse: &'a Image,
    /// The specular cone's radiance.
    pub specular: &'a Image,
    /// The G-buffer's emission.
    pub emission: &'a Image,
}

impl CompositePass {
    /// Compiles the pass's pipelines from the embedded SPIR-V.
    pub fn new(gpu: &Arc<Gpu>) -> Result<Self> {
        let sampled = vk::DescriptorType::COMBINED_IMAGE_SAMPLER;
        let storage = vk::DescriptorType::STORAGE_IMAGE;
        let mut objects = PassObjects::new(gpu);
        let uniform = vk::DescriptorType::UNIFORM_BUFFER;
        let set_layout = objects.push_set_layout(&compute_bindings(&[
            uniform, sampled, sampled, sampled, sampled, storage, storage, storage, storage, storage, sampled,
        ]))?;
        let layout = objects.compute_layout(&[set_layout], 0)?;
        let pipeline = objects.compute(layout, shaders::COMPOSITE_COMP)?;
        let no_sky = SkyTexture::new(gpu, &Sky::uniform(glam::Vec3::ZERO)?)?;
        Ok(Self { gpu: gpu.clone(), _objects: objects, layout, pipeline, no_sky })
    }

    /// Records the composite of `inputs` into `linear` (RGBA32F) and `display` (RGBA8), with
    /// `sky` behind the final image where the frame gathers one.
    pub fn record(
        &self,
        list: &mut PassList<'_>,
        frame: &Buffer,
        gbuffer: &GBuffer,
        inputs: CompositeInputs<'_>,
        sky: Option<&SkyTexture>,
        (linear, display): (&Image, &Image),
    ) -> Result<()> {
        let sky = sky.unwrap_or(&self.no_sky);
        let nearest = gbuffer.sampler();
        // A placeholder may stand for several inputs; the list merges repeated uses.
        let (uses, descriptors) = bind(&[
            Bound::host_uniform(frame),
            Bound::sampled(&gbuffer.depth, nearest),
            Bound::sampled(&gbuffer.normal, nearest),
            Bound::sampled(&gbuffer.base, nearest),
            Bound::sampled(inputs.emission, nearest),
            Bound::storage_read(inputs.direct),
            Bound::storage_read(inputs.diffuse),
            Bound::storage_read(inputs.specular),
            Bound::storage_overwritten(linear),
            Bound::storage_overwritten(display),
            Bound::texture(sky.image.view, sky.sampler),
        ]);
        list.pass("composite", &uses, |cmd| {
            let groups = Groups::covering(gbuffer.width, gbuffer.height, PIXEL_GROUP_EDGE);
            dispatch(&self.gpu, cmd, (self.pipeline, self.layout), &descriptors, &[], groups);
            Ok(())
        })
    }
}
