//! The display pass (`glsl/display.comp`), for auto exposure: shows the composite's linear
//! output in the 8-bit display image as the composite would (`glsl/output_display.glsl`), at
//! the exposure [`crate::passes::exposure`] measured from it.

use std::sync::Arc;

use ash::vk;

use crate::error::Result;
use crate::gpu_constants::PIXEL_GROUP_EDGE;
use crate::passes::composite::Shown;
use crate::passes::sky::SkyTexture;
use crate::shaders;
use crate::vk::pipeline::{Bound, Groups, PassObjects, bind, compute_bindings, dispatch};
use crate::vk::{Access, Buffer, Gpu, Image, PassList};

/// Tone-maps the linear output at a measured exposure. Create once per device.
pub struct DisplayPass {
    gpu: Arc<Gpu>,
    _objects: PassObjects,
    pipeline: (vk::Pipeline, vk::PipelineLayout),
}

impl DisplayPass {
    /// Compiles the pass's pipeline from the embedded SPIR-V.
    pub fn new(gpu: &Arc<Gpu>) -> Result<Self> {
        let mut objects = PassObjects::new(gpu);
        let set = objects.push_set_layout(&compute_bindings(&[
            vk::DescriptorType::UNIFORM_BUFFER,
            vk::DescriptorType::STORAGE_IMAGE,
            vk::DescriptorType::STORAGE_BUFFER,
            vk::DescriptorType::STORAGE_IMAGE,
            vk::DescriptorType::COMBINED_IMAGE_SAMPLER,
        ]))?;
        let layout = objects.compute_layout(&[set], 0)?;
        let pipeline = (objects.compute(layout, shaders::DISPLAY_COMP)?, layout);
        Ok(Self { gpu: gpu.clone(), _objects: objects, pipeline })
    }

    /// Records the display of `linear` at the exposure in `reading` (an
    /// [`crate::passes::exposure::ExposureReading`]) into `shown`; `no_sky` stands in where the
    /// frame gathers no sky.
    pub fn record(
        &self,
        list: &mut PassList<'_>,
        frame: &Buffer,
        (linear, reading): (&Image, &Buffer),
        shown: Shown<'_>,
        no_sky: &SkyTexture,
    ) -> Result<()> {
        let sky = shown.sky.unwrap_or(no_sky);
        let (uses, descriptors) = bind(&[
            Bound::host_uniform(frame),
            Bound::storage_read(linear),
            Bound::storage_buffer(reading, Access::ComputeRead),
            Bound::storage_overwritten(shown.display),
            Bound::texture(sky.image.view, sky.sampler),
        ]);
        let (width, height) = (linear.extent.width, linear.extent.height);
        list.pass("display", &uses, |cmd| {
            dispatch(
                &self.gpu,
                cmd,
                self.pipeline,
                &descriptors,
                &[],
                Groups::covering(width, height, PIXEL_GROUP_EDGE),
            );
            Ok(())
        })
    }
}
