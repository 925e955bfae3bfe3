//! A [`Scene`] uploaded once: one vertex and one index buffer for every primitive, the material
//! table, and mip-mapped sRGB textures.

use std::sync::Arc;

use ash::vk;
use glam::{Mat4, Vec3};
use gpu_allocator::MemoryLocation;

use super::{ColorSpace, Mesh, Scene, Texture, Vertex, Wrap};
use crate::error::{Error, Result, VkResultExt};
use crate::gpu_constants::{ALPHA_MASK, ALPHA_OPAQUE};
use crate::vk::pipeline::Descriptor;
use crate::vk::{Access, Buffer, Gpu, Image, PassList, TexelView, Use, barrier, color_layers};

/// A material as the shaders read it; twin of `GpuMaterial` in glsl/material.glsl.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct GpuMaterial {
    /// Linear RGBA factor.
    pub base_color: [f32; 4],
    /// Linear RGB emission (w unused).
    pub emissive: [f32; 4],
    /// Alpha below which a masked texel is a hole.
    pub alpha_cutoff: f32,
    /// `VOXGI_ALPHA_*` of glsl/material.glsl.
    pub alpha_mode: u32,
    /// glTF metallic factor.
    pub metallic: f32,
    /// glTF roughness factor.
    pub roughness: f32,
}

/// Bytes from one material to the next in the material buffer: a `GpuMaterial` rounded up to
/// the device's minUniformBufferOffsetAlignment (a power of two, at most 256).
fn material_stride(gpu: &Gpu) -> u64 {
    let alignment = gpu.properties.limits.min_uniform_buffer_offset_alignment.max(1);
    (size_of::<GpuMaterial>() as u64).next_multiple_of(alignment)
}

/// How the scene's vertex buffer reads as vertex input: position, normal and uv at locations 0,
/// 1 and 2 of binding 0.
pub struct VertexInput {
    bindings: [vk::VertexInputBindingDescription; 1],
    attributes: Vec<vk::VertexInputAttributeDescription>,
}

impl VertexInput {
    /// The layout of [`crate::scene::Vertex`]: position, normal, uv at locations 0, 1, 2.
    pub fn new() -> Self {
        let attribute =
            |location, format, offset| vk::VertexInputAttributeDescription { location, binding: 0, format, offset };
        Self {
            bindings: [vk::VertexInputBindingDescription {
                binding: 0,
                stride: size_of::<Vertex>() as u32,
                input_rate: vk::VertexInputRate::VERTEX,
            }],
            attributes: vec![
                attribute(0, vk::Format::R32G32B32_SFLOAT, std::mem::offset_of!(Vertex, position) as u32),
                attribute(1, vk::Format::R32G32B32_SFLOAT, std::mem::offset_of!(Vertex, normal) as u32),
                attribute(2, vk::Format::R32G32_SFLOAT, std::mem::offset_of!(Vertex, uv) as u32),
            ],
        }
    }

    /// Position and uv only, for passes that do not shade (shadow maps).
    pub fn without_normals() -> Self {
        let mut input = Self::new();
        input.attributes.retain(|a| a.location != 1);
        input
    }

    /// The pipeline state describing it (borrows `self`).
    pub fn state(&self) -> vk::PipelineVertexInputStateCreateInfo<'_> {
        vk::PipelineVertexInputStateCreateInfo::default()
            .vertex_binding_descriptions(&self.bindings)
            .vertex_attribute_descriptions(&self.attributes)
    }
}

impl Default for VertexInput {
    fn default() -> Self {
        Self::new()
    }
}

/// One indexed draw: a primitive of an instance.
#[derive(Clone, Copy, Debug)]
pub struct DrawCommand {
    /// First index in the shared index buffer.
    pub first_index: u32,
    /// Indices drawn (three per triangle).
    pub index_count: u32,
    /// Added to every index (the primitive's first vertex).
    pub vertex_offset: i32,
    /// Index into the material buffer and the material textures.
    pub material: u32,
    /// The scene instance it draws (index into `Scene::instances`).
    pub instance: usize,
    /// The primitive it draws: (mesh, primitive of the mesh).
    pub primitive: (usize, usize),
    /// Model to world.
    pub transform: Mat4,
    /// The largest side of any of its triangles' model-space bounding boxes: the compute
    /// voxelizer sizes its column tiles by it.
    pub max_triangle_extent: f32,
    /// The columns of the inverse transpose of `transform`'s 3x3 part, padded to vec4 as the
    /// shaders' push constants take them: normals to world space.
    pub normal_to_world: [[f32; 4]; 3],
}

/// The largest side of any triangle's bounding box (0 without triangles); non-finite positions
/// are the validation's business, and count as infinitely large here.
fn max_triangle_extent(primitive: &crate::scene::Primitive) -> f32 {
    let position = |i: &u32| primitive.vertices.get(*i as usize).map_or(Vec3::ZERO, |v| Vec3::from(v.position));
    primitive
        .indices
        .chunks_exact(3)
        .map(|t| {
            let [a, b, c] = [position(&t[0]), position(&t[1]), position(&t[2])];
            let side = a.max(b).max(c) - a.min(b).min(c);
            if side.is_finite() { side.max_element() } else { f32::INFINITY }
        })
        .fold(0.0, f32::max)
}

fn normal_to_world(transform: Mat4) -> [[f32; 4]; 3] {
    let normal = Mat4::from_mat3(glam::Mat3::from_mat4(transform).inverse().transpose());
    [normal.x_axis.to_array(), normal.y_axis.to_array(), normal.z_axis.to_array()]
}

/// Texture and sampler a material samples; absent textures share a 1x1 white one.
#[derive(Clone, Copy, Debug)]
pub struct MaterialTextures {
    /// Base colour (sRGB), or a white stand-in.
    pub base_color: (vk::ImageView, vk::Sampler),
    /// Emission (sRGB), or a white stand-in.
    pub emissive: (vk::ImageView, vk::Sampler),
    /// Metallic (blue) and roughness (green), or a white stand-in.
    pub metallic_roughness: (vk::ImageView, vk::Sampler),
}

/// A scene uploaded for drawing: one vertex buffer and one index buffer holding every
/// primitive, the materials, their textures with mip chains, and one draw per placed primitive.
pub struct GpuScene {
    gpu: Arc<Gpu>,
    /// The vertices (two RGBA32F texels each) and indices as texel buffers, which the compute
    /// voxelizer reads; dropped before the buffers they view.
    pub(crate) vertex_texels: TexelView,
    pub(crate) index_texels: TexelView,
    /// Every primitive's vertices, back to back.
    pub vertex_buffer: Buffer,
    /// Every primitive's indices, back to back (relative to its first vertex).
    pub index_buffer: Buffer,
    /// The [`GpuMaterial`]s, back to back, for the voxelizer's storage-buffer reads.
    pub material_buffer: Buffer,
    /// The same materials one every `material_stride` bytes (the device's uniform offset
    /// alignment or more), so that a draw of the G-buffer and light-view passes binds its
    /// material as a uniform block of its own. The voxelizer keeps the storage buffer, which it
    /// reads once per triangle: from a uniform block, its occupancy-only voxelization of Sponza
    /// ran 15x slower on lavapipe (with attributes it did not; why was not found).
    material_blocks: Buffer,
    material_stride: u64,
    /// Per material, its sampled textures.
    pub material_textures: Vec<MaterialTextures>,
    /// One per placed primitive.
    pub draws: Vec<DrawCommand>,
    /// Per mesh, per primitive: its vertices, as uploaded.
    vertex_counts: Vec<Vec<usize>>,
    /// Every vertex as [`GpuScene::deform`] last moved them, back to back as in
    /// `vertex_buffer`, for the frames that copy them there; `None` before the first.
    deformed: Option<Vec<Vertex>>,
    /// The brightest emissive channel, to normalise stored emission; 0 without emitters.
    pub max_emission: f32,
    /// The smallest roughness any surface can have (see [`Scene::min_roughness`]).
    pub min_roughness: f32,
    textures: Vec<Image>,
    samplers: Vec<vk::Sampler>,
}

impl GpuScene {
    /// Uploads a scene after [`Scene::validate`] accepted it.
    pub fn upload(gpu: &Arc<Gpu>, scene: &Scene) -> Result<Self> {
        scene.validate()?;
        let mut vertices = Vec::new();
        let mut indices = Vec::new();
        let mut ranges = Vec::new();
        for (mesh_index, mesh) in scene.meshes.iter().enumerate() {
            let mut mesh_ranges = Vec::new();
            for (primitive_index, primitive) in mesh.primitives.iter().enumerate() {
                let first_index = u32::try_from(indices.len()).map_err(|_| too_many("indices"))?;
                let vertex_offset = i32::try_from(vertices.len()).map_err(|_| too_many("vertices"))?;
                vertices.extend_from_slice(&primitive.vertices);
                indices.extend_from_slice(&primitive.indices);
                mesh_ranges.push((
                    first_index,
                    primitive.indices.len() as u32,
                    vertex_offset,
                    primitive.material as u32,
                    max_triangle_extent(primitive),
                    (mesh_index, primitive_index),
                ));
            }
            ranges.push(mesh_ranges);
        }
        let draws = scene
            .instances
            .iter()
            .enumerate()
            .flat_map(|(index, instance)| {
                ranges[instance.mesh].iter().filter(|r| r.1 > 0).map(
                    move |&(first_index, index_count, vertex_offset, material, max_triangle_extent, primitive)| {
                        DrawCommand {
                            first_index,
                            index_count,
                            vertex_offset,
                            material,
                            instance: index,
                            primitive,
                            transform: instance.transform,
                            max_triangle_extent,
                            normal_to_world: normal_to_world(instance.transform),
                        }
                    },
                )
            })
            .collect();
        let materials: Vec<GpuMaterial> = scene
            .materials
            .iter()
            .map(|m| GpuMaterial {
                base_color: m.base_color.to_array(),
                emissive: m.emissive.extend(0.0).to_array(),
                alpha_cutoff: m.coverage_cutoff().unwrap_or(m.alpha_cutoff),
                alpha_mode: if m.coverage_cutoff().is_some() { ALPHA_MASK } else { ALPHA_OPAQUE },
                metallic: m.metallic,
                roughness: m.roughness,
            })
            .collect();

        // The compute voxelizer reads both through texel views.
        let texels = vk::BufferUsageFlags::STORAGE_TEXEL_BUFFER;
        let vertex_buffer = device_buffer(
            gpu,
            "scene vertices",
            bytemuck::cast_slice(&vertices),
            vk::BufferUsageFlags::VERTEX_BUFFER | texels,
        )?;
        let index_buffer = device_buffer(
            gpu,
            "scene indices",
            bytemuck::cast_slice(&indices),
            vk::BufferUsageFlags::INDEX_BUFFER | texels,
        )?;
        let vertex_texels =
            TexelView::new(&vertex_buffer, "scene vertices as texels", vk::Format::R32G32B32A32_SFLOAT, 16)?;
        let index_texels = TexelView::new(&index_buffer, "scene indices as texels", vk::Format::R32_UINT, 4)?;
        let material_buffer =
            Buffer::with_data(gpu, "scene materials", &materials, vk::BufferUsageFlags::STORAGE_BUFFER)?;
        let material_stride = material_stride(gpu);
        let mut material_bytes = vec![0u8; materials.len() * material_stride as usize];
        for (slot, material) in material_bytes.chunks_exact_mut(material_stride as usize).zip(&materials) {
            slot[..size_of::<GpuMaterial>()].copy_from_slice(bytemuck::bytes_of(material));
        }
        let material_blocks =
            Buffer::with_data(gpu, "scene material blocks", &material_bytes, vk::BufferUsageFlags::UNIFORM_BUFFER)?;

        let mut sources: Vec<Texture> = scene.textures.clone();
        // glTF multiplies factors by textures, so an absent texture reads as white.
        sources.push(Texture {
            name: "default white".into(),
            width: 1,
            height: 1,
            rgba8: Arc::new(vec![255; 4]),
            color_space: ColorSpace::Linear,
            wrap: [Wrap::Repeat; 2],
            linear_filter: true,
        });
        let white = scene.textures.len();
        let textures = upload_textures(gpu, &sources)?;
        let mut samplers = Vec::with_capacity(sources.len());
        for (texture, image) in sources.iter().zip(&textures) {
            samplers.push(create_sampler(gpu, texture, image.mip_levels)?);
        }
        let slot = |texture: Option<usize>| {
            let i = texture.unwrap_or(white);
            (textures[i].view, samplers[i])
        };
        let material_textures = scene
            .materials
            .iter()
            .map(|m| MaterialTextures {
                base_color: slot(m.base_color_texture),
                emissive: slot(m.emissive_texture),
                metallic_roughness: slot(m.metallic_roughness_texture),
            })
            .collect();
        let vertex_counts =
            scene.meshes.iter().map(|mesh| mesh.primitives.iter().map(|p| p.vertices.len()).collect()).collect();
        Ok(Self {
            gpu: gpu.clone(),
            vertex_counts,
            deformed: None,
            vertex_texels,
            index_texels,
            vertex_buffer,
            index_buffer,
            material_buffer,
            material_blocks,
            material_stride,
            material_textures,
            draws,
            max_emission: scene.max_emission(),
            min_roughness: scene.min_roughness(),
            textures,
            samplers,
        })
    }

    /// GPU memory held by the textures and their mip chains.
    pub fn texture_bytes(&self) -> u64 {
        self.textures.iter().map(Image::bytes).sum()
    }
}

impl Drop for GpuScene {
    fn drop(&mut self) {
        for &sampler in &self.samplers {
            // SAFETY: the owner guarantees the GPU is done with the scene.
            unsafe { self.gpu.device.destroy_sampler(sampler, None) };
        }
    }
}

fn too_many(what: &str) -> Error {
    Error::Limit {
        what: "scene size",
        requested: u64::from(u32::MAX) + 1,
        limit: u64::from(u32::MAX),
        why: if what == "indices" { "indices are addressed with 32 bits" } else { "vertex offsets are 32-bit signed" },
    }
}

/// A device-local buffer filled through a staging copy.
fn device_buffer(gpu: &Arc<Gpu>, name: &str, bytes: &[u8], usage: vk::BufferUsageFlags) -> Result<Buffer> {
    let staging = Buffer::with_data(gpu, &format!("{name} staging"), bytes, vk::BufferUsageFlags::TRANSFER_SRC)?;
    let buffer = Buffer::new(
        gpu,
        name,
        bytes.len() as u64,
        usage | vk::BufferUsageFlags::TRANSFER_DST,
        MemoryLocation::GpuOnly,
    )?;
    gpu.submit_and_wait(|cmd| {
        let region = [vk::BufferCopy::default().size(bytes.len().max(4) as u64)];
        // SAFETY: both buffers are at least region.size bytes and idle.
        unsafe { gpu.device.cmd_copy_buffer(cmd, staging.raw, buffer.raw, &region) };
        Ok(())
    })?;
    Ok(buffer)
}

fn mip_count(width: u32, height: u32) -> u32 {
    32 - width.max(height).max(1).leading_zeros()
}

/// Uploads every texture as R8G8B8A8_SRGB (colour) or _UNORM (data) and fills its mip chain
/// with linear blits, in one submission. Devices that cannot blit-filter a format get a single
/// level.
fn upload_textures(gpu: &Arc<Gpu>, textures: &[Texture]) -> Result<Vec<Image>> {
    let can_blit = |format: vk::Format| {
        // SAFETY: plain query on the physical device.
        let features = unsafe { gpu.instance.get_physical_device_format_properties(gpu.physical_device, format) }
            .optimal_tiling_features;
        features.contains(
            vk::FormatFeatureFlags::BLIT_SRC
                | vk::FormatFeatureFlags::BLIT_DST
                | vk::FormatFeatureFlags::SAMPLED_IMAGE_FILTER_LINEAR,
        )
    };
    let max_dimension = gpu.properties.limits.max_image_dimension2_d;
    let mut images = Vec::with_capacity(textures.len());
    let mut staging = Vec::with_capacity(textures.len());
    for texture in textures {
        if texture.width > max_dimension || texture.height > max_dimension {
            return Err(Error::Limit {
                what: "texture dimension",
                requested: u64::from(texture.width.max(texture.height)),
                limit: u64::from(max_dimension),
                why: "maxImageDimension2D of the device",
            });
        }
        let format = match texture.color_space {
            ColorSpace::Srgb => vk::Format::R8G8B8A8_SRGB,
            ColorSpace::Linear => vk::Format::R8G8B8A8_UNORM,
        };
        let levels = if can_blit(format) { mip_count(texture.width, texture.height) } else { 1 };
        let extent = vk::Extent3D { width: texture.width, height: texture.height, depth: 1 };
        images.push(Image::new(
            gpu,
            &texture.name,
            vk::ImageType::TYPE_2D,
            extent,
            format,
            levels,
            vk::ImageUsageFlags::SAMPLED | vk::ImageUsageFlags::TRANSFER_DST | vk::ImageUsageFlags::TRANSFER_SRC,
        )?);
        staging.push(Buffer::with_data(gpu, "texture staging", &texture.rgba8, vk::BufferUsageFlags::TRANSFER_SRC)?);
    }
    let device = &gpu.device;
    gpu.submit_and_wait(|cmd| {
        for (image, source) in images.iter().zip(&staging) {
            // The staging buffer holds level 0's width * height * 4 bytes.
            let region = [vk::BufferImageCopy::default().image_subresource(color_layers(0)).image_extent(image.extent)];
            image.record_first_copy(cmd, source, &region);
            record_mip_chain(device, cmd, image);
        }
        Ok(())
    })?;
    Ok(images)
}

/// Level 0 is in TRANSFER_DST_OPTIMAL; leaves every level SHADER_READ_ONLY_OPTIMAL.
fn record_mip_chain(device: &ash::Device, cmd: vk::CommandBuffer, image: &Image) {
    let transfer_write = (vk::PipelineStageFlags2::ALL_TRANSFER, vk::AccessFlags2::TRANSFER_WRITE);
    let transfer_read = (vk::PipelineStageFlags2::ALL_TRANSFER, vk::AccessFlags2::TRANSFER_READ);
    let shader_read = (vk::PipelineStageFlags2::ALL_GRAPHICS, vk::AccessFlags2::SHADER_SAMPLED_READ);
    let (mut width, mut height) = (image.extent.width as i32, image.extent.height as i32);
    for level in 1..image.mip_levels {
        barrier::image_mips_layout(
            device,
            cmd,
            image.raw,
            (level - 1, 1),
            (vk::ImageLayout::TRANSFER_DST_OPTIMAL, vk::ImageLayout::TRANSFER_SRC_OPTIMAL),
            transfer_write,
            transfer_read,
        );
        let (next_width, next_height) = ((width / 2).max(1), (height / 2).max(1));
        let blit = [vk::ImageBlit::default()
            .src_subresource(color_layers(level - 1))
            .src_offsets([vk::Offset3D::default(), vk::Offset3D { x: width, y: height, z: 1 }])
            .dst_subresource(color_layers(level))
            .dst_offsets([vk::Offset3D::default(), vk::Offset3D { x: next_width, y: next_height, z: 1 }])];
        // SAFETY: source level is TRANSFER_SRC_OPTIMAL, destination level TRANSFER_DST_OPTIMAL,
        // and the format supports linear blits (checked by the caller).
        unsafe {
            device.cmd_blit_image(
                cmd,
                image.raw,
                vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                image.raw,
                vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                &blit,
                vk::Filter::LINEAR,
            )
        };
        barrier::image_mips_layout(
            device,
            cmd,
            image.raw,
            (level - 1, 1),
            (vk::ImageLayout::TRANSFER_SRC_OPTIMAL, vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL),
            transfer_read,
            shader_read,
        );
        (width, height) = (next_width, next_height);
    }
    barrier::image_mips_layout(
        device,
        cmd,
        image.raw,
        (image.mip_levels - 1, 1),
        (vk::ImageLayout::TRANSFER_DST_OPTIMAL, vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL),
        transfer_write,
        shader_read,
    );
}

fn create_sampler(gpu: &Gpu, texture: &Texture, mip_levels: u32) -> Result<vk::Sampler> {
    let address = |wrap: Wrap| match wrap {
        Wrap::Repeat => vk::SamplerAddressMode::REPEAT,
        Wrap::MirroredRepeat => vk::SamplerAddressMode::MIRRORED_REPEAT,
        Wrap::ClampToEdge => vk::SamplerAddressMode::CLAMP_TO_EDGE,
    };
    let filter = if texture.linear_filter { vk::Filter::LINEAR } else { vk::Filter::NEAREST };
    let info = vk::SamplerCreateInfo::default()
        .mag_filter(filter)
        .min_filter(filter)
        .mipmap_mode(vk::SamplerMipmapMode::LINEAR)
        .address_mode_u(address(texture.wrap[0]))
        .address_mode_v(address(texture.wrap[1]))
        .address_mode_w(vk::SamplerAddressMode::REPEAT)
        .max_lod(mip_levels as f32);
    // SAFETY: valid device and create info.
    unsafe { gpu.device.create_sampler(&info, None) }.vk("vkCreateSampler")
}

impl GpuScene {
    /// Material `material` as a uniform block of its own: a draw's shaders read their material
    /// with one load for all their invocations (indexed in a storage buffer, llvmpipe loads it
    /// invocation by invocation).
    pub fn material_uniform(&self, material: usize) -> Descriptor<'_> {
        let offset = material as u64 * self.material_stride;
        Descriptor::UniformRange(&self.material_blocks, offset, size_of::<GpuMaterial>() as u64)
    }

    /// Places the scene's instances anew (`transforms[i]` for instance i, as
    /// [`Scene::pose`] gives them): the draws recorded from now on use them. Refuses a count
    /// other than the scene's instances, and non-finite transforms.
    pub fn place_instances(&mut self, transforms: &[Mat4]) -> Result<()> {
        let instances = self.draws.iter().map(|d| d.instance + 1).max().unwrap_or(0);
        if transforms.len() < instances {
            return Err(crate::Error::InvalidArgument(format!(
                "{} instance transforms for a scene of {instances} instances",
                transforms.len()
            )));
        }
        if let Some(bad) = transforms.iter().position(|t| !t.is_finite()) {
            return Err(crate::Error::InvalidArgument(format!("instance {bad}'s transform is not finite")));
        }
        for draw in &mut self.draws {
            draw.transform = transforms[draw.instance];
            draw.normal_to_world = normal_to_world(draw.transform);
        }
        Ok(())
    }

    /// Moves the scene's vertices to those of `meshes` (the meshes it was uploaded from,
    /// deformed: as many vertices in each primitive, the indices unchanged): the draws recorded
    /// from now on size their voxelization by the new triangles, and a frame that copies
    /// [`GpuScene::deformed_vertices`] into the vertex buffer (the GI frame does, before it
    /// re-voxelizes dynamic objects) draws them. Refuses other counts and non-finite positions,
    /// naming the primitive.
    pub fn deform(&mut self, meshes: &[Mesh]) -> Result<()> {
        let counts: Vec<Vec<usize>> =
            meshes.iter().map(|mesh| mesh.primitives.iter().map(|p| p.vertices.len()).collect()).collect();
        if counts != self.vertex_counts {
            return Err(Error::InvalidArgument(format!(
                "deformed meshes of {:?} vertices (per mesh, per primitive) for a scene of {:?}",
                counts, self.vertex_counts
            )));
        }
        for (m, mesh) in meshes.iter().enumerate() {
            for (p, primitive) in mesh.primitives.iter().enumerate() {
                if primitive.vertices.iter().any(|v| !Vec3::from(v.position).is_finite()) {
                    return Err(Error::InvalidArgument(format!(
                        "mesh {m} '{}', primitive {p}: a deformed position is not finite",
                        mesh.name
                    )));
                }
            }
        }
        for draw in &mut self.draws {
            draw.max_triangle_extent = max_triangle_extent(&meshes[draw.primitive.0].primitives[draw.primitive.1]);
        }
        let vertices = meshes.iter().flat_map(|mesh| &mesh.primitives).flat_map(|p| p.vertices.iter().copied());
        self.deformed = Some(vertices.collect());
        Ok(())
    }

    /// The vertices [`GpuScene::deform`] last moved them to; `None` while they are as uploaded.
    pub fn deformed_vertices(&self) -> Option<&[Vertex]> {
        self.deformed.as_deref()
    }

    /// Records a copy of `staging` (holding [`GpuScene::deformed_vertices`], written by the host
    /// for this frame) into the vertex buffer, as the pass "vertices".
    pub(crate) fn record_vertex_upload(&self, list: &mut PassList<'_>, staging: &Buffer) -> Result<()> {
        let bytes = self.vertex_buffer.size.min(staging.size);
        let uses =
            [Use::buffer(staging, Access::TransferRead), Use::buffer(&self.vertex_buffer, Access::TransferWrite)];
        list.pass("vertices", &uses, |cmd| {
            let region = [vk::BufferCopy::default().size(bytes)];
            // SAFETY: both buffers hold at least `bytes`; the list ordered the copy after every
            // earlier use of the vertex buffer.
            unsafe { self.gpu.device.cmd_copy_buffer(cmd, staging.raw, self.vertex_buffer.raw, &region) };
            Ok(())
        })
    }
}
