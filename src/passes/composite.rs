//! The composite (`glsl/composite.comp`): direct + AO × indirect + specular + emission (AO
//! darkens only the indirect, ambient term) into the linear image (RGBA32F, NaN where no
//! geometry), the requested output untone-mapped; with a fixed exposure it also writes the
//! 8-bit display image: lit outputs × 2^exposure, tone-mapped with the ACES fit of Narkowicz
//! (2015) and sRGB-encoded, the sky behind the final image where the frame gathers one (see
//! `glsl/output_display.glsl` for AO, normals and depth). With auto exposure
//! (`glsl/composite_linear.comp`) it writes the linear image alone, and the display pass shows
//! it once the exposure is measured ([`crate::passes::exposure`], [`crate::passes::display`]).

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

/// Combines direct light, AO × indirect, specular and emission into the linear output, and
/// with a fixed exposure shows it in the display image.
pub struct CompositePass {
    gpu: Arc<Gpu>,
    _objects: PassObjects,
    /// Writes the linear output and the display image.
    shown: (vk::Pipeline, vk::PipelineLayout),
    /// Writes the linear output alone.
    linear_only: (vk::Pipeline, vk::PipelineLayout),
    /// Bound where the frame gathers no sky (the shader then reads none).
    no_sky: SkyTexture,
}

/// Where the composite shows its output: the display image and the sky behind it.
#[derive(Clone, Copy)]
pub struct Shown<'a> {
    /// The 8-bit display image.
    pub display: &'a Image,
    /// The sky behind the final image, where the frame gathers one.
    pub sky: Option<&'a SkyTexture>,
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
        let inputs = [uniform, sampled, sampled, sampled, sampled, storage, storage, storage, storage];
        let shown_set = objects.push_set_layout(&compute_bindings(&[&inputs[..], &[storage, sampled]].concat()))?;
        let shown_layout = objects.compute_layout(&[shown_set], 0)?;
        let shown = (objects.compute(shown_layout, shaders::COMPOSITE_COMP)?, shown_layout);
        let linear_set = objects.push_set_layout(&compute_bindings(&inputs))?;
        let linear_layout = objects.compute_layout(&[linear_set], 0)?;
        let linear_only = (objects.compute(linear_layout, shaders::COMPOSITE_LINEAR_COMP)?, linear_layout);
        let no_sky = SkyTexture::new(gpu, &Sky::uniform(glam::Vec3::ZERO)?)?;
        Ok(Self { gpu: gpu.clone(), _objects: objects, shown, linear_only, no_sky })
    }

    /// The stand-in sky texture bound where a frame gathers none.
    pub fn no_sky(&self) -> &SkyTexture {
        &self.no_sky
    }

    /// Records the composite of `inputs` into `linear` (RGBA32F), and into `shown`'s display
    /// image (RGBA8) where given.
    pub fn record(
        &self,
        list: &mut PassList<'_>,
        frame: &Buffer,
        gbuffer: &GBuffer,
        inputs: CompositeInputs<'_>,
        linear: &Image,
        shown: Option<Shown<'_>>,
    ) -> Result<()> {
        let nearest = gbuffer.sampler();
        // A placeholder may stand for several inputs; the list merges repeated uses.
        let mut bound = vec![
            Bound::host_uniform(frame),
            Bound::sampled(&gbuffer.depth, nearest),
            Bound::sampled(&gbuffer.normal, nearest),
            Bound::sampled(&gbuffer.base, nearest),
            Bound::sampled(inputs.emission, nearest),
            Bound::storage_read(inputs.direct),
            Bound::storage_read(inputs.diffuse),
            Bound::storage_read(inputs.specular),
            Bound::storage_overwritten(linear),
        ];
        if let Some(shown) = shown {
            let sky = shown.sky.unwrap_or(&self.no_sky);
            bound.extend([Bound::storage_overwritten(shown.display), Bound::texture(sky.image.view, sky.sampler)]);
        }
        let (uses, descriptors) = bind(&bound);
        let pipeline = if shown.is_some() { self.shown } else { self.linear_only };
        list.pass("composite", &uses, |cmd| {
            let groups = Groups::covering(gbuffer.width, gbuffer.height, PIXEL_GROUP_EDGE);
            dispatch(&self.gpu, cmd, pipeline, &descriptors, &[], groups);
            Ok(())
        })
    }
}
