//! The G-buffer (glsl/gbuffer.{vert,frag}): the scene seen by a pinhole camera with dynamic
//! rendering into depth (reverse, D32), the shading normal facing the camera, the textured base
//! colour (alpha-masked texels discarded), metallic-roughness and, for scenes that emit, the
//! emitted radiance.

use std::sync::Arc;

use ash::vk;

use crate::error::{Error, Result};
use crate::scene::{DrawCommand, GpuScene, VertexInput};
use crate::shaders;
use crate::vk::pipeline::{Descriptor, PassObjects, RasterTargets, binding, push_descriptors, sampler};
use crate::vk::{Access, Buffer, Gpu, Image, ImageDesc, PassList, Use};

/// Reverse-Z depth.
pub const DEPTH_FORMAT: vk::Format = vk::Format::D32_SFLOAT;
/// World-space normal.
pub const NORMAL_FORMAT: vk::Format = vk::Format::R16G16B16A16_SFLOAT;
/// Base colour.
pub const BASE_FORMAT: vk::Format = vk::Format::R8G8B8A8_SRGB;
/// Metallic (r) and roughness (g).
pub const MATERIAL_FORMAT: vk::Format = vk::Format::R8G8_UNORM;
/// Emitted radiance (scenes with emitters only).
pub const EMISSION_FORMAT: vk::Format = vk::Format::R16G16B16A16_SFLOAT;

/// Per-draw push constants of the rasterising passes; twin of `DrawPush` in glsl/draw.glsl.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct DrawPush {
    /// Model to world.
    pub model: [[f32; 4]; 4],
    /// The inverse transpose of `model` (columns).
    pub normal_to_world: [[f32; 4]; 3],
    /// The light view rendered (light-view pass only).
    pub view: u32,
}

const _: () = assert!(size_of::<DrawPush>() <= 128, "Vulkan guarantees only 128 bytes of push constants");

impl DrawPush {
    /// The push constants of `draw`, rendered into layer `view`.
    pub fn new(draw: &DrawCommand, view: u32) -> Self {
        Self { model: draw.transform.to_cols_array_2d(), normal_to_world: draw.normal_to_world, view }
    }
}

/// The G-buffer images of one frame.
pub struct GBuffer {
    gpu: Arc<Gpu>,
    /// Pixels across.
    pub width: u32,
    /// Pixels down.
    pub height: u32,
    /// See [`DEPTH_FORMAT`].
    pub depth: Image,
    /// See [`NORMAL_FORMAT`].
    pub normal: Image,
    /// See [`BASE_FORMAT`].
    pub base: Image,
    /// See [`MATERIAL_FORMAT`].
    pub material: Image,
    /// Only for scenes that emit.
    pub emission: Option<Image>,
    sampler: vk::Sampler,
}

impl GBuffer {
    /// Allocates the targets for a `width` × `height` frame (with an emission target if
    /// `emission`).
    pub fn new(gpu: &Arc<Gpu>, width: u32, height: u32, emission: bool) -> Result<Self> {
        let usage = vk::ImageUsageFlags::SAMPLED | vk::ImageUsageFlags::TRANSFER_SRC;
        let colour = |name: &str, format| {
            Image::with_desc(
                gpu,
                name,
                &ImageDesc::image_2d(width, height, format, usage | vk::ImageUsageFlags::COLOR_ATTACHMENT),
            )
        };
        let depth = Image::with_desc(
            gpu,
            "g-buffer depth",
            &ImageDesc::image_2d(width, height, DEPTH_FORMAT, usage | vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT),
        )?;
        let normal = colour("g-buffer normal", NORMAL_FORMAT)?;
        let base = colour("g-buffer base colour", BASE_FORMAT)?;
        let material = colour("g-buffer metallic-roughness", MATERIAL_FORMAT)?;
        let emission = if emission { Some(colour("g-buffer emission", EMISSION_FORMAT)?) } else { None };
        let sampler = nearest_sampler(gpu)?;
        Ok(Self { gpu: gpu.clone(), width, height, depth, normal, base, material, emission, sampler })
    }

    /// A G-buffer of the engine's own images (wrapped with [`Image::from_raw`]), which the
    /// engine renders itself: depth in [`DEPTH_FORMAT`] (reverse-Z, cleared to 0, rendered with
    /// [`crate::gi::view_projection`]), the world-space shading normal turned towards the camera
    /// in [`NORMAL_FORMAT`], the base colour in [`BASE_FORMAT`], metallic (r) and roughness (g)
    /// in [`MATERIAL_FORMAT`], and optionally emitted radiance multiplied by
    /// [`crate::gi::radiance_scale`] in [`EMISSION_FORMAT`]; all of
    /// one size with SAMPLED usage. Refuses images of another format, size or usage, naming them.
    pub fn from_images(
        gpu: &Arc<Gpu>,
        depth: Image,
        normal: Image,
        base: Image,
        material: Image,
        emission: Option<Image>,
    ) -> Result<Self> {
        let (width, height) = (depth.extent.width, depth.extent.height);
        let expected = [
            ("depth", &depth, DEPTH_FORMAT),
            ("normal", &normal, NORMAL_FORMAT),
            ("base colour", &base, BASE_FORMAT),
            ("metallic-roughness", &material, MATERIAL_FORMAT),
        ];
        let emission_check = emission.as_ref().map(|image| ("emission", image, EMISSION_FORMAT));
        for (name, image, format) in expected.into_iter().chain(emission_check) {
            let problem = if image.format != format {
                Some(format!("is {:?}, not {format:?}", image.format))
            } else if (image.extent.width, image.extent.height) != (width, height) || image.extent.depth != 1 {
                Some(format!(
                    "is {}x{}x{}, not {width}x{height} like the depth image",
                    image.extent.width, image.extent.height, image.extent.depth
                ))
            } else if !image.usage.contains(vk::ImageUsageFlags::SAMPLED) {
                Some(format!("lacks SAMPLED usage ({:?})", image.usage))
            } else {
                None
            };
            if let Some(problem) = problem {
                return Err(Error::InvalidArgument(format!("the engine's G-buffer {name} image {problem}")));
            }
        }
        let sampler = nearest_sampler(gpu)?;
        Ok(Self { gpu: gpu.clone(), width, height, depth, normal, base, material, emission, sampler })
    }

    /// Nearest, clamped: the passes that read the G-buffer fetch texels.
    pub fn sampler(&self) -> vk::Sampler {
        self.sampler
    }

    /// The colour attachments, in attachment order.
    pub fn colour_targets(&self) -> impl Iterator<Item = &Image> {
        [&self.normal, &self.base, &self.material].into_iter().chain(self.emission.iter())
    }

    /// GPU memory it holds.
    pub fn bytes(&self) -> u64 {
        self.depth.bytes() + self.colour_targets().map(Image::bytes).sum::<u64>()
    }

    /// Every G-buffer image as sampled by compute, which the passes that sample the G-buffer
    /// (direct light, the cones) declare besides what they bind: so the images an engine hands
    /// voxgi all end in the layout the contract of [`crate::gi::GiRenderer::record_frame`] names,
    /// whichever of them the frame reads.
    pub fn hand_back_uses(&self) -> Vec<Use<'_>> {
        let images = std::iter::once(&self.depth).chain(self.colour_targets());
        images.map(|image| Use::image(image, Access::ComputeSampled)).collect()
    }
}

impl Drop for GBuffer {
    fn drop(&mut self) {
        // SAFETY: the owner guarantees the GPU is done with the frame.
        unsafe { self.gpu.device.destroy_sampler(self.sampler, None) };
    }
}

/// A nearest, clamp-to-edge sampler, for images read texel by texel.
pub(crate) fn nearest_sampler(gpu: &Gpu) -> Result<vk::Sampler> {
    sampler(gpu, vk::Filter::NEAREST, vk::SamplerAddressMode::CLAMP_TO_EDGE, 0.0, None)
}

/// The G-buffer pipelines. Create once per device.
pub struct GBufferPass {
    gpu: Arc<Gpu>,
    _objects: PassObjects,
    layout: vk::PipelineLayout,
    pipeline: vk::Pipeline,
    emissive_pipeline: vk::Pipeline,
}

const GRAPHICS: vk::ShaderStageFlags =
    vk::ShaderStageFlags::from_raw(vk::ShaderStageFlags::VERTEX.as_raw() | vk::ShaderStageFlags::FRAGMENT.as_raw());

impl GBufferPass {
    /// Compiles the pass's pipelines from the embedded SPIR-V.
    pub fn new(gpu: &Arc<Gpu>) -> Result<Self> {
        let mut objects = PassObjects::new(gpu);
        let sampled = vk::DescriptorType::COMBINED_IMAGE_SAMPLER;
        let fragment = vk::ShaderStageFlags::FRAGMENT;
        let set_layout = objects.push_set_layout(&[
            binding(0, vk::DescriptorType::UNIFORM_BUFFER, 1, GRAPHICS),
            binding(1, vk::DescriptorType::UNIFORM_BUFFER, 1, fragment),
            binding(2, sampled, 1, fragment),
            binding(3, sampled, 1, fragment),
            binding(4, sampled, 1, fragment),
        ])?;
        let layout = objects.layout(&[set_layout], GRAPHICS, size_of::<DrawPush>() as u32)?;
        let vertex_input = VertexInput::new();
        let plain = [NORMAL_FORMAT, BASE_FORMAT, MATERIAL_FORMAT];
        let emissive = [NORMAL_FORMAT, BASE_FORMAT, MATERIAL_FORMAT, EMISSION_FORMAT];
        let mut targets = RasterTargets {
            vertex: shaders::GBUFFER_VERT,
            geometry: None,
            fragment: shaders::GBUFFER_FRAG,
            vertex_input: vertex_input.state(),
            color_formats: &plain,
            depth: Some((DEPTH_FORMAT, vk::CompareOp::GREATER)),
            constants: &[],
        };
        let pipeline = objects.raster(layout, &targets)?;
        targets.fragment = shaders::GBUFFER_EMISSIVE_FRAG;
        targets.color_formats = &emissive;
        let emissive_pipeline = objects.raster(layout, &targets)?;
        Ok(Self { gpu: gpu.clone(), _objects: objects, layout, pipeline, emissive_pipeline })
    }

    /// Records the G-buffer of `scenes` (the static scene and its dynamic objects) seen as
    /// `frame` (the frame constants) describes.
    pub fn record(
        &self,
        list: &mut PassList<'_>,
        scenes: &[&GpuScene],
        gbuffer: &GBuffer,
        frame: &Buffer,
    ) -> Result<()> {
        let mut uses = vec![Use::image(&gbuffer.depth, Access::DepthAttachment).discard()];
        uses.extend(gbuffer.colour_targets().map(|image| Use::image(image, Access::ColorAttachment).discard()));
        uses.extend(scenes.iter().map(|scene| Use::buffer(&scene.vertex_buffer, Access::VertexRead)));
        let device = &self.gpu.device;
        list.pass("g-buffer", &uses, |cmd| {
            let extent = vk::Extent2D { width: gbuffer.width, height: gbuffer.height };
            let colours: Vec<_> = gbuffer.colour_targets().map(|image| cleared_colour(image.view)).collect();
            let depth = cleared_depth(gbuffer.depth.view);
            let rendering = vk::RenderingInfo::default()
                .render_area(vk::Rect2D { offset: vk::Offset2D::default(), extent })
                .layer_count(1)
                .color_attachments(&colours)
                .depth_attachment(&depth);
            let pipeline = if gbuffer.emission.is_some() { self.emissive_pipeline } else { self.pipeline };
            // SAFETY: cmd is recording outside a render pass; the attachments are in the layouts the
            // pass list put them in, and the scene outlives the submission.
            unsafe {
                device.cmd_begin_rendering(cmd, &rendering);
                device.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::GRAPHICS, pipeline);
            }
            set_viewport(device, cmd, extent);
            for scene in scenes {
                draw_scene(&self.gpu, cmd, self.layout, scene, 0, |material| {
                    let textures = &scene.material_textures[material];
                    vec![
                        Descriptor::Uniform(frame),
                        scene.material_uniform(material),
                        Descriptor::Texture(textures.base_color.0, textures.base_color.1),
                        Descriptor::Texture(textures.metallic_roughness.0, textures.metallic_roughness.1),
                        Descriptor::Texture(textures.emissive.0, textures.emissive.1),
                    ]
                });
            }
            // SAFETY: closes the rendering begun above.
            unsafe { device.cmd_end_rendering(cmd) };
            Ok(())
        })
    }
}

/// A colour attachment cleared to 0 and stored.
pub(crate) fn cleared_colour(view: vk::ImageView) -> vk::RenderingAttachmentInfo<'static> {
    vk::RenderingAttachmentInfo::default()
        .image_view(view)
        .image_layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL)
        .load_op(vk::AttachmentLoadOp::CLEAR)
        .store_op(vk::AttachmentStoreOp::STORE)
        .clear_value(vk::ClearValue { color: vk::ClearColorValue { float32: [0.0; 4] } })
}

/// A reverse-depth attachment cleared to 0 (infinitely far) and stored.
pub(crate) fn cleared_depth(view: vk::ImageView) -> vk::RenderingAttachmentInfo<'static> {
    vk::RenderingAttachmentInfo::default()
        .image_view(view)
        .image_layout(vk::ImageLayout::DEPTH_ATTACHMENT_OPTIMAL)
        .load_op(vk::AttachmentLoadOp::CLEAR)
        .store_op(vk::AttachmentStoreOp::STORE)
        .clear_value(vk::ClearValue { depth_stencil: vk::ClearDepthStencilValue { depth: 0.0, stencil: 0 } })
}

/// A viewport and scissor covering `extent`, depth range [0, 1].
pub(crate) fn set_viewport(device: &ash::Device, cmd: vk::CommandBuffer, extent: vk::Extent2D) {
    let viewport = [vk::Viewport {
        x: 0.0,
        y: 0.0,
        width: extent.width as f32,
        height: extent.height as f32,
        min_depth: 0.0,
        max_depth: 1.0,
    }];
    let scissor = [vk::Rect2D { offset: vk::Offset2D::default(), extent }];
    // SAFETY: cmd is recording with a pipeline whose viewport and scissor are dynamic.
    unsafe {
        device.cmd_set_viewport(cmd, 0, &viewport);
        device.cmd_set_scissor(cmd, 0, &scissor);
    }
}

/// Draws every draw of `scene` with the bound pipeline and `layout`, pushing the descriptors
/// `descriptors_for(material)` whenever the material changes.
pub(crate) fn draw_scene<'a>(
    gpu: &Gpu,
    cmd: vk::CommandBuffer,
    layout: vk::PipelineLayout,
    scene: &'a GpuScene,
    view: u32,
    descriptors_for: impl Fn(usize) -> Vec<Descriptor<'a>>,
) {
    let device = &gpu.device;
    // SAFETY: inside a rendering scope with a pipeline of `layout` bound; the buffers outlive
    // the submission.
    unsafe {
        device.cmd_bind_vertex_buffers(cmd, 0, &[scene.vertex_buffer.raw], &[0]);
        device.cmd_bind_index_buffer(cmd, scene.index_buffer.raw, 0, vk::IndexType::UINT32);
    }
    let mut bound_material = None;
    for draw in &scene.draws {
        let material = draw.material as usize;
        if bound_material != Some(material) {
            push_descriptors(gpu, cmd, vk::PipelineBindPoint::GRAPHICS, (layout, 0), &descriptors_for(material));
            bound_material = Some(material);
        }
        let push = DrawPush::new(draw, view);
        // SAFETY: as above; the push range covers DrawPush for both stages.
        unsafe {
            device.cmd_push_constants(cmd, layout, GRAPHICS, 0, bytemuck::bytes_of(&push));
            device.cmd_draw_indexed(cmd, draw.index_count, 1, draw.first_index, draw.vertex_offset, 0);
        }
    }
}
