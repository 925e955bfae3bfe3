//! Light views (glsl/light_view.{vert,frag}): the scene rendered from each light into layers of
//! 2D-array maps. Depth serves as the shadow map of the direct-light pass; for light injection
//! the same render also keeps, per texel, the normal facing the light and the base colour of the
//! first surface the light meets (a light-view map, as in Crassin et al. 2011). The
//! shadow-only variant renders depth alone.

use std::sync::Arc;

use ash::vk;

use crate::error::Result;
use crate::passes::gbuffer::{BASE_FORMAT, DEPTH_FORMAT, DrawPush, NORMAL_FORMAT, draw_scene, set_viewport};
use crate::scene::{GpuScene, VertexInput};
use crate::shaders;
use crate::vk::pipeline::{Descriptor, PassObjects, RasterTargets, binding, sampler};
use crate::vk::{Access, Buffer, Gpu, Image, ImageDesc, PassList, Use};

/// The maps of every light view, one layer per view.
pub struct LightMaps {
    gpu: Arc<Gpu>,
    /// Texels along each side of a map.
    pub size: u32,
    /// One layer per light view.
    pub layers: u32,
    /// Reverse depth (1 at the near plane, 0 where the light sees nothing).
    pub depth: Image,
    /// Light-view maps for injection (absent when only shadows are needed).
    pub normal: Option<Image>,
    /// Base colour seen by the light, for injection.
    pub base: Option<Image>,
    /// Depth comparison (GREATER_OR_EQUAL: the receiver is lit when it is at least as near as
    /// the map's surface) with linear filtering: 2x2 percentage-closer filtering.
    shadow_sampler: vk::Sampler,
    nearest_sampler: vk::Sampler,
}

impl LightMaps {
    /// Allocates `layers` maps of `size`² texels (and the injection maps if `injection`).
    pub fn new(gpu: &Arc<Gpu>, size: u32, layers: u32, injection: bool) -> Result<Self> {
        let layers = layers.max(1);
        let desc = |format, attachment| ImageDesc {
            image_type: vk::ImageType::TYPE_2D,
            extent: vk::Extent3D { width: size, height: size, depth: 1 },
            format,
            mip_levels: 1,
            array_layers: layers,
            array: true,
            usage: vk::ImageUsageFlags::SAMPLED | vk::ImageUsageFlags::TRANSFER_SRC | attachment,
        };
        let colour = vk::ImageUsageFlags::COLOR_ATTACHMENT;
        let depth = Image::with_desc(
            gpu,
            "light-view depth",
            &desc(DEPTH_FORMAT, vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT),
        )?;
        let (normal, base) = if injection {
            (
                Some(Image::with_desc(gpu, "light-view normal", &desc(NORMAL_FORMAT, colour))?),
                Some(Image::with_desc(gpu, "light-view base colour", &desc(BASE_FORMAT, colour))?),
            )
        } else {
            (None, None)
        };
        let edge = vk::SamplerAddressMode::CLAMP_TO_EDGE;
        let shadow_sampler = sampler(gpu, vk::Filter::LINEAR, edge, 0.0, Some(vk::CompareOp::GREATER_OR_EQUAL))?;
        let nearest_sampler = match crate::passes::gbuffer::nearest_sampler(gpu) {
            Ok(sampler) => sampler,
            Err(e) => {
                // SAFETY: the sampler is unused.
                unsafe { gpu.device.destroy_sampler(shadow_sampler, None) };
                return Err(e);
            }
        };
        Ok(Self { gpu: gpu.clone(), size, layers, depth, normal, base, shadow_sampler, nearest_sampler })
    }

    /// Whether the normal and colour maps exist.
    pub fn has_injection_maps(&self) -> bool {
        self.normal.is_some()
    }

    /// The depth-comparison sampler of the shadow lookups (2×2 percentage-closer filtering).
    pub fn shadow_sampler(&self) -> vk::Sampler {
        self.shadow_sampler
    }

    /// Point sampling, for injection's texel reads.
    pub fn nearest_sampler(&self) -> vk::Sampler {
        self.nearest_sampler
    }

    /// Every image it holds.
    pub fn images(&self) -> impl Iterator<Item = &Image> {
        std::iter::once(&self.depth).chain(self.normal.iter()).chain(self.base.iter())
    }

    /// GPU memory it holds.
    pub fn bytes(&self) -> u64 {
        self.images().map(Image::bytes).sum()
    }

    /// What a pass that samples the maps declares.
    pub fn read_uses(&self) -> Vec<Use<'_>> {
        self.images().map(|image| Use::image(image, Access::ComputeSampled)).collect()
    }
}

impl Drop for LightMaps {
    fn drop(&mut self) {
        // SAFETY: the owner guarantees the GPU is done with the maps.
        unsafe {
            self.gpu.device.destroy_sampler(self.shadow_sampler, None);
            self.gpu.device.destroy_sampler(self.nearest_sampler, None);
        }
    }
}

/// The light-view pipelines. Create once per device.
pub struct LightViewPass {
    gpu: Arc<Gpu>,
    _objects: PassObjects,
    layout: vk::PipelineLayout,
    shadow_pipeline: vk::Pipeline,
    injection_pipeline: vk::Pipeline,
}

impl LightViewPass {
    /// Compiles the pass's pipelines from the embedded SPIR-V.
    pub fn new(gpu: &Arc<Gpu>) -> Result<Self> {
        let mut objects = PassObjects::new(gpu);
        let graphics = vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT;
        let fragment = vk::ShaderStageFlags::FRAGMENT;
        let set_layout = objects.push_set_layout(&[
            binding(0, vk::DescriptorType::STORAGE_BUFFER, 1, graphics),
            binding(1, vk::DescriptorType::STORAGE_BUFFER, 1, fragment),
            binding(2, vk::DescriptorType::COMBINED_IMAGE_SAMPLER, 1, fragment),
        ])?;
        let layout = objects.layout(&[set_layout], graphics, size_of::<DrawPush>() as u32)?;
        let shadow_input = VertexInput::without_normals();
        let vertex_input = VertexInput::new();
        let maps = [NORMAL_FORMAT, BASE_FORMAT];
        let mut targets = RasterTargets {
            vertex: shaders::LIGHT_VIEW_SHADOW_VERT,
            geometry: None,
            fragment: shaders::LIGHT_VIEW_SHADOW_FRAG,
            vertex_input: shadow_input.state(),
            color_formats: &[],
            depth: Some((DEPTH_FORMAT, vk::CompareOp::GREATER)),
            constants: &[],
        };
        let shadow_pipeline = objects.raster(layout, &targets)?;
        targets.vertex = shaders::LIGHT_VIEW_VERT;
        targets.fragment = shaders::LIGHT_VIEW_FRAG;
        targets.vertex_input = vertex_input.state();
        targets.color_formats = &maps;
        let injection_pipeline = objects.raster(layout, &targets)?;
        Ok(Self { gpu: gpu.clone(), _objects: objects, layout, shadow_pipeline, injection_pipeline })
    }

    /// Records every view of `views` (the GpuLightView buffer, one view per layer of `maps`)
    /// into its layer, as one pass.
    pub fn record(
        &self,
        list: &mut PassList<'_>,
        scenes: &[&GpuScene],
        maps: &LightMaps,
        views: &Buffer,
    ) -> Result<()> {
        let uses: Vec<Use> = std::iter::once(Use::image(&maps.depth, Access::DepthAttachment).discard())
            .chain(maps.normal.iter().chain(maps.base.iter()).map(|i| Use::image(i, Access::ColorAttachment).discard()))
            .collect();
        let device = &self.gpu.device;
        let name = format!("light views ({} x {}^2)", maps.layers, maps.size);
        list.pass(&name, &uses, |cmd| {
            let extent = vk::Extent2D { width: maps.size, height: maps.size };
            let pipeline = if maps.has_injection_maps() { self.injection_pipeline } else { self.shadow_pipeline };
            for layer in 0..maps.layers {
                let view_of = |image: &Image| image.layer_views[layer as usize];
                let colours: Vec<vk::RenderingAttachmentInfo> = maps
                    .normal
                    .iter()
                    .chain(maps.base.iter())
                    .map(|image| {
                        vk::RenderingAttachmentInfo::default()
                            .image_view(view_of(image))
                            .image_layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL)
                            .load_op(vk::AttachmentLoadOp::CLEAR)
                            .store_op(vk::AttachmentStoreOp::STORE)
                            .clear_value(vk::ClearValue { color: vk::ClearColorValue { float32: [0.0; 4] } })
                    })
                    .collect();
                let depth = vk::RenderingAttachmentInfo::default()
                    .image_view(view_of(&maps.depth))
                    .image_layout(vk::ImageLayout::DEPTH_ATTACHMENT_OPTIMAL)
                    .load_op(vk::AttachmentLoadOp::CLEAR)
                    .store_op(vk::AttachmentStoreOp::STORE)
                    .clear_value(vk::ClearValue {
                        depth_stencil: vk::ClearDepthStencilValue { depth: 0.0, stencil: 0 },
                    });
                let rendering = vk::RenderingInfo::default()
                    .render_area(vk::Rect2D { offset: vk::Offset2D::default(), extent })
                    .layer_count(1)
                    .color_attachments(&colours)
                    .depth_attachment(&depth);
                // SAFETY: cmd is recording outside a render pass; the layer views are in the
                // layouts the pass list put their images in.
                unsafe {
                    device.cmd_begin_rendering(cmd, &rendering);
                    device.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::GRAPHICS, pipeline);
                }
                set_viewport(device, cmd, extent);
                for scene in scenes {
                    draw_scene(&self.gpu, cmd, self.layout, scene, layer, |material| {
                        let texture = scene.material_textures[material].base_color;
                        vec![
                            Descriptor::Storage(views),
                            Descriptor::Storage(&scene.material_buffer),
                            Descriptor::Texture(texture.0, texture.1),
                        ]
                    });
                }
                // SAFETY: closes the rendering begun above.
                unsafe { device.cmd_end_rendering(cmd) };
            }
            Ok(())
        })
    }
}
