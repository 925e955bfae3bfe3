//! Light views (`glsl/light_view.{vert,frag}`): the scene rendered from each light into layers
//! of 2D-array maps. Six 90° views for a point light; one perspective view for a spot light up
//! to a 60° outer cone (six beyond, since one view's texels stretch by 1/cos² towards its edge);
//! one orthographic view over the scene's bounding sphere for a directional light. Lights with
//! zero intensity or colour are off: no views.
//!
//! Depth serves as the shadow map of the direct-light pass; for light injection the same render
//! keeps, per texel, the normal facing the light and the base colour of the first surface the
//! light meets (a light-view map, as in Crassin et al. 2011). With an injection stride N > 1
//! ([`crate::gi::RenderSettings::injection_stride`]) the shadow maps are rendered depth only and
//! the injection maps, N times smaller along each side, by a second render of their own, so
//! shadows keep their resolution while injection reads N² fewer texels.
//!
//! A render can be limited to areas of layers ([`LayerArea`]): after a dynamic object moved only
//! the texels of the views that see where it was or is are cleared and drawn again (the render
//! area and scissor bound both), and the other texels keep their contents.

use std::sync::Arc;

use ash::vk;

use crate::error::Result;
use crate::passes::gbuffer::{
    BASE_FORMAT, DEPTH_FORMAT, DrawPush, NORMAL_FORMAT, cleared_colour, cleared_depth, draw_scene, set_viewport,
};
use crate::scene::{GpuScene, VertexInput};
use crate::shaders;
use crate::vk::pipeline::{Descriptor, PassObjects, RasterTargets, binding, sampler};
use crate::vk::{Access, Buffer, Gpu, Image, ImageDesc, PassList, Use};

/// The light tables and maps a pass reads: the tables are the frame's own, host-written (so
/// they need no barrier), the maps the scene's.
#[derive(Clone, Copy)]
pub struct LightBuffers<'a> {
    /// The light table.
    pub lights: &'a Buffer,
    /// The light views.
    pub views: &'a Buffer,
    /// The shadow maps.
    pub maps: &'a LightMaps,
}

/// The maps of every light view, one layer per view.
pub struct LightMaps {
    gpu: Arc<Gpu>,
    /// Texels along each side of a map.
    pub size: u32,
    /// One layer per light view.
    pub layers: u32,
    /// Reverse depth (1 at the near plane, 0 where the light sees nothing).
    pub depth: Image,
    /// The injection maps' own depth when they are smaller than the shadow maps (else they
    /// share `depth`).
    pub injection_depth: Option<Image>,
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
    /// Allocates `layers` shadow maps of `size`² texels, and injection maps of
    /// `injection_size`² (`size` or a divisor of it) if asked for.
    pub fn new(gpu: &Arc<Gpu>, size: u32, layers: u32, injection_size: Option<u32>) -> Result<Self> {
        let layers = layers.max(1);
        if let Some(injection) = injection_size.filter(|&i| i == 0 || size % i != 0) {
            return Err(crate::Error::InvalidArgument(format!(
                "light-view injection maps of {injection} texels must divide the shadow maps' {size}"
            )));
        }
        let desc = |size: u32, format, attachment| ImageDesc {
            image_type: vk::ImageType::TYPE_2D,
            extent: vk::Extent3D { width: size, height: size, depth: 1 },
            format,
            mip_levels: 1,
            array_layers: layers,
            array: true,
            usage: vk::ImageUsageFlags::SAMPLED | vk::ImageUsageFlags::TRANSFER_SRC | attachment,
        };
        let colour = vk::ImageUsageFlags::COLOR_ATTACHMENT;
        let depth_target = vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT;
        let depth = Image::with_desc(gpu, "light-view depth", &desc(size, DEPTH_FORMAT, depth_target))?;
        let (injection_depth, normal, base) = match injection_size {
            Some(injection) => (
                (injection != size)
                    .then(|| {
                        Image::with_desc(
                            gpu,
                            "light-view injection depth",
                            &desc(injection, DEPTH_FORMAT, depth_target),
                        )
                    })
                    .transpose()?,
                Some(Image::with_desc(gpu, "light-view normal", &desc(injection, NORMAL_FORMAT, colour))?),
                Some(Image::with_desc(gpu, "light-view base colour", &desc(injection, BASE_FORMAT, colour))?),
            ),
            None => (None, None, None),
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
        Ok(Self {
            gpu: gpu.clone(),
            size,
            layers,
            depth,
            injection_depth,
            normal,
            base,
            shadow_sampler,
            nearest_sampler,
        })
    }

    /// Texels along each side of the injection maps (`size` or a divisor of it), if they exist.
    pub fn injection_size(&self) -> Option<u32> {
        self.normal.as_ref().map(|normal| normal.extent.width)
    }

    /// The depth the injection maps were rendered with.
    pub fn injection_depth_image(&self) -> &Image {
        self.injection_depth.as_ref().unwrap_or(&self.depth)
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
        std::iter::once(&self.depth)
            .chain(self.injection_depth.iter())
            .chain(self.normal.iter())
            .chain(self.base.iter())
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

/// A layer for [`LightViewPass::record`] to draw: all of it, or only the texels `[first x,
/// first y, end x, end y]` of the shadow maps (`texels[0]`) and of the injection maps
/// (`texels[1]`; the same where they share the shadow maps' size), the rest kept.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct LayerArea {
    /// The layer (light view).
    pub layer: u32,
    /// The part drawn; `None`: all of it.
    pub texels: Option<[[u32; 4]; 2]>,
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
            binding(0, vk::DescriptorType::UNIFORM_BUFFER, 1, graphics),
            binding(1, vk::DescriptorType::UNIFORM_BUFFER, 1, fragment),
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

    /// Records the views of `layers` (areas of them) from `views` (the GpuLightView buffer, one
    /// view per layer of `maps`) into their layers, as one pass: one render with the injection
    /// maps when they share the shadow maps' size, else the shadow depth and then the smaller
    /// injection maps. The other layers, and the texels outside a layer's area, keep what they
    /// hold.
    pub fn record(
        &self,
        list: &mut PassList<'_>,
        scenes: &[&GpuScene],
        lights: LightBuffers<'_>,
        layers: &[LayerArea],
    ) -> Result<()> {
        let (maps, views) = (lights.maps, lights.views);
        let injection: Vec<&Image> = maps.normal.iter().chain(maps.base.iter()).collect();
        // Every layer rewritten: what the images held need not be kept.
        let whole = layers.len() as u32 == maps.layers && layers.iter().all(|area| area.texels.is_none());
        let written =
            |image, access| if whole { Use::image(image, access).discard() } else { Use::image(image, access) };
        let uses: Vec<Use> = std::iter::once(&maps.depth)
            .chain(maps.injection_depth.iter())
            .map(|image| written(image, Access::DepthAttachment))
            .chain(injection.iter().map(|image| written(image, Access::ColorAttachment)))
            .chain(scenes.iter().map(|scene| Use::buffer(&scene.vertex_buffer, Access::VertexRead)))
            .collect();
        let parts = layers.iter().filter(|area| area.texels.is_some()).count();
        let count = match (whole, parts) {
            (true, _) => maps.layers.to_string(),
            (false, 0) => format!("{} of {}", layers.len(), maps.layers),
            (false, _) => format!("{} of {}, {parts} in part", layers.len(), maps.layers),
        };
        let name = match (&maps.injection_depth, maps.injection_size()) {
            (Some(_), Some(injection)) => {
                format!("light views ({count} x {}^2, injection {injection}^2)", maps.size)
            }
            _ => format!("light views ({count} x {}^2)", maps.size),
        };
        // The shadow depth alone unless the injection maps share it; then the injection maps.
        let shadow_alone = (maps.injection_depth.is_some() || injection.is_empty())
            .then(|| (self.shadow_pipeline, &maps.depth, &[][..], 0));
        let with_injection =
            maps.injection_size().map(|_| (self.injection_pipeline, maps.injection_depth_image(), &injection[..], 1));
        list.pass(&name, &uses, |cmd| {
            for (pipeline, depth, colours, part) in shadow_alone.into_iter().chain(with_injection) {
                self.render_layers(cmd, scenes, views, layers, pipeline, (depth, colours), part);
            }
            Ok(())
        })
    }

    /// Renders each view of `layers` into its layer of `depth` and `colours` with `pipeline`,
    /// within the areas' texels `[part]` where they have an area.
    #[allow(clippy::too_many_arguments)]
    fn render_layers(
        &self,
        cmd: vk::CommandBuffer,
        scenes: &[&GpuScene],
        views: &Buffer,
        layers: &[LayerArea],
        pipeline: vk::Pipeline,
        (depth, colours): (&Image, &[&Image]),
        part: usize,
    ) {
        let device = &self.gpu.device;
        let extent = vk::Extent2D { width: depth.extent.width, height: depth.extent.height };
        for area in layers {
            let layer = area.layer;
            // The render area bounds the clear and the stores as well as the drawing (the
            // scissor): texels outside it keep what they held.
            let rect = match area.texels.map(|texels| texels[part]) {
                Some([x0, y0, x1, y1]) => vk::Rect2D {
                    offset: vk::Offset2D { x: x0.min(extent.width) as i32, y: y0.min(extent.height) as i32 },
                    extent: vk::Extent2D {
                        width: x1.min(extent.width).saturating_sub(x0),
                        height: y1.min(extent.height).saturating_sub(y0),
                    },
                },
                None => vk::Rect2D { offset: vk::Offset2D::default(), extent },
            };
            if rect.extent.width == 0 || rect.extent.height == 0 {
                continue;
            }
            let view_of = |image: &Image| image.layer_views[layer as usize];
            let colour_attachments: Vec<_> = colours.iter().map(|image| cleared_colour(view_of(image))).collect();
            let depth_attachment = cleared_depth(view_of(depth));
            let rendering = vk::RenderingInfo::default()
                .render_area(rect)
                .layer_count(1)
                .color_attachments(&colour_attachments)
                .depth_attachment(&depth_attachment);
            // SAFETY: cmd is recording outside a render pass; the layer views are in the
            // layouts the pass list put their images in.
            unsafe {
                device.cmd_begin_rendering(cmd, &rendering);
                device.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::GRAPHICS, pipeline);
            }
            set_viewport(device, cmd, extent);
            // SAFETY: as above; the scissor is dynamic state of both pipelines.
            unsafe { device.cmd_set_scissor(cmd, 0, &[rect]) };
            for scene in scenes {
                draw_scene(&self.gpu, cmd, self.layout, scene, layer, |material| {
                    let texture = scene.material_textures[material].base_color;
                    vec![
                        Descriptor::Uniform(views),
                        scene.material_uniform(material),
                        Descriptor::Texture(texture.0, texture.1),
                    ]
                });
            }
            // SAFETY: closes the rendering begun above.
            unsafe { device.cmd_end_rendering(cmd) };
        }
    }
}
