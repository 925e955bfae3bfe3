//! Shader modules and descriptor plumbing shared by the passes.

use ash::vk;

use crate::error::{Error, Result, VkResultExt};
use crate::vk::{Access, Use};

/// A shader module from embedded SPIR-V (see `shaders`).
pub fn shader_module(device: &ash::Device, spirv: &[u8]) -> Result<vk::ShaderModule> {
    let words = ash::util::read_spv(&mut std::io::Cursor::new(spirv))
        .map_err(|e| Error::InvalidArgument(format!("embedded SPIR-V is malformed: {e}")))?;
    let info = vk::ShaderModuleCreateInfo::default().code(&words);
    // SAFETY: the code is SPIR-V produced by shaderc for Vulkan 1.3 at build time.
    unsafe { device.create_shader_module(&info, None) }.vk("vkCreateShaderModule")
}

/// A sampler with `filter` for magnification and minification, nearest mip selection up to
/// `max_lod`, `address` on every axis (borders transparent black) and, for shadow maps, a depth
/// comparison.
pub(crate) fn sampler(
    gpu: &crate::vk::Gpu,
    filter: vk::Filter,
    address: vk::SamplerAddressMode,
    max_lod: f32,
    compare: Option<vk::CompareOp>,
) -> Result<vk::Sampler> {
    let info = vk::SamplerCreateInfo::default()
        .mag_filter(filter)
        .min_filter(filter)
        .mipmap_mode(vk::SamplerMipmapMode::NEAREST)
        .address_mode_u(address)
        .address_mode_v(address)
        .address_mode_w(address)
        .border_color(vk::BorderColor::FLOAT_TRANSPARENT_BLACK)
        .max_lod(max_lod)
        .compare_enable(compare.is_some())
        .compare_op(compare.unwrap_or(vk::CompareOp::NEVER));
    // SAFETY: valid device and create info.
    unsafe { gpu.device.create_sampler(&info, None) }.vk("vkCreateSampler")
}

/// One binding of a descriptor set layout.
pub fn binding(
    index: u32,
    kind: vk::DescriptorType,
    count: u32,
    stages: vk::ShaderStageFlags,
) -> vk::DescriptorSetLayoutBinding<'static> {
    vk::DescriptorSetLayoutBinding::default()
        .binding(index)
        .descriptor_type(kind)
        .descriptor_count(count)
        .stage_flags(stages)
}

/// Bindings 0, 1, 2, … of one descriptor each, of the given kinds, for a compute shader.
pub fn compute_bindings(kinds: &[vk::DescriptorType]) -> Vec<vk::DescriptorSetLayoutBinding<'static>> {
    (0u32..).zip(kinds).map(|(index, &kind)| binding(index, kind, 1, vk::ShaderStageFlags::COMPUTE)).collect()
}

/// A descriptor set layout of `bindings`.
pub fn descriptor_set_layout(
    gpu: &crate::vk::Gpu,
    bindings: &[vk::DescriptorSetLayoutBinding<'_>],
) -> Result<vk::DescriptorSetLayout> {
    let info = vk::DescriptorSetLayoutCreateInfo::default().bindings(bindings);
    // SAFETY: valid device and bindings.
    let layout = unsafe { gpu.device.create_descriptor_set_layout(&info, None) }.vk("vkCreateDescriptorSetLayout")?;
    register_set_layout(gpu, layout, bindings);
    Ok(layout)
}

/// Notes `layout`'s bindings, against which the shaders of pipelines using it are checked.
fn register_set_layout(
    gpu: &crate::vk::Gpu,
    layout: vk::DescriptorSetLayout,
    bindings: &[vk::DescriptorSetLayoutBinding<'_>],
) {
    let copies = bindings.iter().map(|b| binding(b.binding, b.descriptor_type, b.descriptor_count, b.stage_flags));
    let mut interfaces = gpu.interfaces.lock().unwrap_or_else(|poisoned| poisoned.into_inner());
    interfaces.sets.insert(layout, copies.collect());
}

/// A pipeline layout over the set layouts `sets` with `push` ranges, noted with its sets.
pub fn pipeline_layout(
    gpu: &crate::vk::Gpu,
    sets: &[vk::DescriptorSetLayout],
    push: &[vk::PushConstantRange],
) -> Result<vk::PipelineLayout> {
    let info = vk::PipelineLayoutCreateInfo::default().set_layouts(sets).push_constant_ranges(push);
    // SAFETY: valid device; the set layouts are alive.
    let layout = unsafe { gpu.device.create_pipeline_layout(&info, None) }.vk("vkCreatePipelineLayout")?;
    let mut interfaces = gpu.interfaces.lock().unwrap_or_else(|poisoned| poisoned.into_inner());
    interfaces.layouts.insert(layout, sets.to_vec());
    Ok(layout)
}

/// Checks that `layout` binds every descriptor `spirv` declares (see [`super::reflect`]).
fn check_shader(gpu: &crate::vk::Gpu, layout: vk::PipelineLayout, spirv: &[u8]) -> Result<()> {
    let name =
        crate::shaders::ALL.iter().find(|(_, code)| *code == spirv).map_or("an embedded shader", |(name, _)| name);
    let interfaces = gpu.interfaces.lock().unwrap_or_else(|poisoned| poisoned.into_inner());
    let sets = interfaces.layouts.get(&layout).ok_or_else(|| {
        Error::InvalidArgument(format!("{name}: its pipeline layout was not made through voxgi's pipeline helpers"))
    })?;
    let bindings: Vec<&[vk::DescriptorSetLayoutBinding<'_>]> =
        sets.iter().map(|set| interfaces.sets.get(set).map_or(&[][..], Vec::as_slice)).collect();
    super::reflect::check_interface(name, spirv, &bindings)
}

/// A pool that holds exactly `sets` sets with the given descriptor totals.
pub fn descriptor_pool(
    device: &ash::Device,
    sets: u32,
    sizes: &[vk::DescriptorPoolSize],
) -> Result<vk::DescriptorPool> {
    let info = vk::DescriptorPoolCreateInfo::default().max_sets(sets.max(1)).pool_sizes(sizes);
    // SAFETY: valid device and sizes.
    unsafe { device.create_descriptor_pool(&info, None) }.vk("vkCreateDescriptorPool")
}

/// Allocates one set per layout from `pool`.
pub fn allocate_sets(
    device: &ash::Device,
    pool: vk::DescriptorPool,
    layouts: &[vk::DescriptorSetLayout],
) -> Result<Vec<vk::DescriptorSet>> {
    if layouts.is_empty() {
        return Ok(Vec::new());
    }
    let info = vk::DescriptorSetAllocateInfo::default().descriptor_pool(pool).set_layouts(layouts);
    // SAFETY: the pool was sized for these layouts.
    unsafe { device.allocate_descriptor_sets(&info) }.vk("vkAllocateDescriptorSets")
}

/// A compute pipeline from embedded SPIR-V with entry point `main`.
pub fn compute_pipeline(gpu: &crate::vk::Gpu, layout: vk::PipelineLayout, spirv: &[u8]) -> Result<vk::Pipeline> {
    specialized_compute_pipeline(gpu, layout, spirv, &[])
}

/// The entries of `constants` as specialization constants 0, 1, 2, ... (32 bits each).
fn specialization_entries(constants: &[u32]) -> Vec<vk::SpecializationMapEntry> {
    (0..constants.len() as u32)
        .map(|id| vk::SpecializationMapEntry { constant_id: id, offset: 4 * id, size: 4 })
        .collect()
}

/// Like [`compute_pipeline`], with `constants` as its specialization constants 0, 1, 2, ...
/// The shader's descriptors are checked against `layout` first.
pub fn specialized_compute_pipeline(
    gpu: &crate::vk::Gpu,
    layout: vk::PipelineLayout,
    spirv: &[u8],
    constants: &[u32],
) -> Result<vk::Pipeline> {
    check_shader(gpu, layout, spirv)?;
    let device = &gpu.device;
    let module = shader_module(device, spirv)?;
    let entries = specialization_entries(constants);
    let specialization = vk::SpecializationInfo::default().map_entries(&entries).data(bytemuck::cast_slice(constants));
    let stage = vk::PipelineShaderStageCreateInfo::default()
        .stage(vk::ShaderStageFlags::COMPUTE)
        .module(module)
        .name(c"main")
        .specialization_info(&specialization);
    let info = vk::ComputePipelineCreateInfo::default().stage(stage).layout(layout);
    // SAFETY: the module and layout are valid; the module is destroyed after creation returns.
    let pipelines = unsafe { device.create_compute_pipelines(vk::PipelineCache::null(), &[info], None) };
    // SAFETY: pipeline creation has returned.
    unsafe { device.destroy_shader_module(module, None) };
    pipelines.map_err(|(_, result)| result).vk("vkCreateComputePipelines").map(|p| p[0])
}

/// Binds `buffers` (whole) to bindings 0, 1, 2, ... of `set` as storage buffers.
pub fn write_storage_buffers(device: &ash::Device, set: vk::DescriptorSet, buffers: &[&crate::vk::Buffer]) {
    let infos: Vec<[vk::DescriptorBufferInfo; 1]> = buffers
        .iter()
        .map(|b| [vk::DescriptorBufferInfo { buffer: b.raw, offset: 0, range: vk::WHOLE_SIZE }])
        .collect();
    let writes: Vec<_> = infos
        .iter()
        .enumerate()
        .map(|(i, info)| {
            vk::WriteDescriptorSet::default()
                .dst_set(set)
                .dst_binding(i as u32)
                .descriptor_type(vk::DescriptorType::STORAGE_BUFFER)
                .buffer_info(info)
        })
        .collect();
    // SAFETY: the set and every buffer are alive, and the set's bindings are storage buffers.
    unsafe { device.update_descriptor_sets(&writes, &[]) };
}

/// One descriptor a pass pushes when it records (VK_KHR_push_descriptor), at the binding of its
/// position in the list.
#[derive(Clone, Copy)]
pub enum Descriptor<'a> {
    /// A uniform buffer.
    Uniform(&'a crate::vk::Buffer),
    /// `size` bytes of a uniform buffer from `offset` (a multiple of the device's
    /// minUniformBufferOffsetAlignment): one element of a table bound as its own block.
    UniformRange(&'a crate::vk::Buffer, vk::DeviceSize, vk::DeviceSize),
    /// A storage buffer.
    Storage(&'a crate::vk::Buffer),
    /// A storage image's whole view, in GENERAL layout.
    StorageImage(&'a crate::vk::Image),
    /// Storage image views (one mip level each, or an array binding), in GENERAL layout.
    StorageViews(&'a [vk::ImageView]),
    /// A sampled image, in the layout the pass list gives sampled images.
    Sampled(&'a crate::vk::Image, vk::Sampler),
    /// A sampled image view of `image`, in that image's sampled layout.
    SampledView(&'a crate::vk::Image, vk::ImageView, vk::Sampler),
    /// A static texture (uploaded once, left in SHADER_READ_ONLY_OPTIMAL) with its sampler.
    Texture(vk::ImageView, vk::Sampler),
    /// A storage texel buffer.
    Texels(&'a crate::vk::TexelView),
}

/// A resource a pass binds, declared once: the descriptor its shader finds at the binding of
/// the declaration's position, and how the pass uses it, from which the pass list derives the
/// barrier. So a pass cannot bind one image and synchronize another.
#[derive(Clone, Copy)]
pub struct Bound<'a> {
    descriptor: Descriptor<'a>,
    /// `None` for what the host writes before the submission (uniform constants): no barrier.
    used: Option<Use<'a>>,
}

impl<'a> Bound<'a> {
    /// A uniform buffer the host writes before the submission (visible to the GPU without a
    /// barrier).
    pub fn host_uniform(buffer: &'a crate::vk::Buffer) -> Self {
        Self { descriptor: Descriptor::Uniform(buffer), used: None }
    }

    /// A storage buffer the host writes before the submission and shaders only read: no
    /// barrier.
    pub fn host_storage(buffer: &'a crate::vk::Buffer) -> Self {
        Self { descriptor: Descriptor::Storage(buffer), used: None }
    }

    /// An image sampled by compute shaders through `sampler`.
    pub fn sampled(image: &'a crate::vk::Image, sampler: vk::Sampler) -> Self {
        Self { descriptor: Descriptor::Sampled(image, sampler), used: Some(Use::image(image, Access::ComputeSampled)) }
    }

    /// An image written once when it was made and only sampled since (a stand-in for an absent
    /// input): no barrier.
    pub fn constant_sampled(image: &'a crate::vk::Image, sampler: vk::Sampler) -> Self {
        Self { descriptor: Descriptor::Sampled(image, sampler), used: None }
    }

    /// A static texture (uploaded once and left in SHADER_READ_ONLY_OPTIMAL) sampled through
    /// `sampler`: no barrier.
    pub fn texture(view: vk::ImageView, sampler: vk::Sampler) -> Self {
        Self { descriptor: Descriptor::Texture(view, sampler), used: None }
    }

    /// A storage image compute shaders load from.
    pub fn storage_read(image: &'a crate::vk::Image) -> Self {
        Self { descriptor: Descriptor::StorageImage(image), used: Some(Use::image(image, Access::ComputeRead)) }
    }

    /// A uniform buffer an earlier pass wrote on the GPU (the octree's build state).
    pub fn uniform(buffer: &'a crate::vk::Buffer) -> Self {
        Self { descriptor: Descriptor::Uniform(buffer), used: Some(Use::buffer(buffer, Access::ComputeRead)) }
    }

    /// A storage buffer compute shaders use as `access` says.
    pub fn storage_buffer(buffer: &'a crate::vk::Buffer, access: Access) -> Self {
        Self { descriptor: Descriptor::Storage(buffer), used: Some(Use::buffer(buffer, access)) }
    }

    /// A storage texel buffer `view` of `buffer`, used as `access` says.
    pub fn texels(view: &'a crate::vk::TexelView, buffer: &'a crate::vk::Buffer, access: Access) -> Self {
        Self { descriptor: Descriptor::Texels(view), used: Some(Use::buffer(buffer, access)) }
    }

    /// Storage views (mip levels or layers) of `image`, used as `access` says.
    pub fn storage_views(image: &'a crate::vk::Image, views: &'a [vk::ImageView], access: Access) -> Self {
        Self { descriptor: Descriptor::StorageViews(views), used: Some(Use::image(image, access)) }
    }

    /// Storage views a shader variant binds but does not read (its binding must still hold a
    /// valid descriptor): no barrier.
    pub fn unread_views(views: &'a [vk::ImageView]) -> Self {
        Self { descriptor: Descriptor::StorageViews(views), used: None }
    }

    /// A storage image a shader variant binds but does not touch: no barrier.
    pub fn unread_image(image: &'a crate::vk::Image) -> Self {
        Self { descriptor: Descriptor::StorageImage(image), used: None }
    }

    /// A storage image compute shaders use as `access` says.
    pub fn storage_image(image: &'a crate::vk::Image, access: Access) -> Self {
        Self { descriptor: Descriptor::StorageImage(image), used: Some(Use::image(image, access)) }
    }

    /// The same, its earlier contents not kept (see [`Use::discard`]).
    pub fn discard(mut self) -> Self {
        self.used = self.used.map(Use::discard);
        self
    }

    /// A storage image compute shaders overwrite whole (its earlier contents need not be kept).
    pub fn storage_overwritten(image: &'a crate::vk::Image) -> Self {
        let used = Use::image(image, Access::ComputeWrite).discard();
        Self { descriptor: Descriptor::StorageImage(image), used: Some(used) }
    }
}

/// The uses (for the pass list's barrier) and the descriptors (bindings 0, 1, 2, ...) of `bound`.
pub fn bind<'a>(bound: &[Bound<'a>]) -> (Vec<Use<'a>>, Vec<Descriptor<'a>>) {
    (bound.iter().filter_map(|b| b.used).collect(), bound.iter().map(|b| b.descriptor).collect())
}

/// Pushes `descriptors` to bindings 0, 1, 2, ... of set `set` of `layout`.
pub fn push_descriptors(
    gpu: &crate::vk::Gpu,
    cmd: vk::CommandBuffer,
    bind_point: vk::PipelineBindPoint,
    (layout, set): (vk::PipelineLayout, u32),
    descriptors: &[Descriptor<'_>],
) {
    let buffer_info =
        |buffer: &crate::vk::Buffer| vk::DescriptorBufferInfo { buffer: buffer.raw, offset: 0, range: vk::WHOLE_SIZE };
    let image_info = |view, sampler, image_layout| vk::DescriptorImageInfo { sampler, image_view: view, image_layout };
    let sampled = |image: &crate::vk::Image| crate::vk::pass_list::sampled_layout(image);
    // Where a descriptor's info lives: its index in `buffers`, `images` or `texels`.
    enum Info {
        Buffer(usize),
        Image(usize),
        Texels(usize),
    }
    // Every info lives in these vectors, which are not resized after the writes point into them.
    let mut buffers: Vec<[vk::DescriptorBufferInfo; 1]> = Vec::with_capacity(descriptors.len());
    let mut images: Vec<Vec<vk::DescriptorImageInfo>> = Vec::with_capacity(descriptors.len());
    let mut texels: Vec<[vk::BufferView; 1]> = Vec::with_capacity(descriptors.len());
    let mut kinds = Vec::with_capacity(descriptors.len());
    for descriptor in descriptors {
        let mut buffer = |info| {
            buffers.push([info]);
            Info::Buffer(buffers.len() - 1)
        };
        let mut image = |infos| {
            images.push(infos);
            Info::Image(images.len() - 1)
        };
        kinds.push(match *descriptor {
            Descriptor::Uniform(b) => (vk::DescriptorType::UNIFORM_BUFFER, buffer(buffer_info(b))),
            Descriptor::UniformRange(b, offset, range) => {
                (vk::DescriptorType::UNIFORM_BUFFER, buffer(vk::DescriptorBufferInfo { buffer: b.raw, offset, range }))
            }
            Descriptor::Storage(b) => (vk::DescriptorType::STORAGE_BUFFER, buffer(buffer_info(b))),
            Descriptor::StorageImage(i) => (
                vk::DescriptorType::STORAGE_IMAGE,
                image(vec![image_info(i.view, vk::Sampler::null(), vk::ImageLayout::GENERAL)]),
            ),
            Descriptor::StorageViews(views) => (
                vk::DescriptorType::STORAGE_IMAGE,
                image(views.iter().map(|&v| image_info(v, vk::Sampler::null(), vk::ImageLayout::GENERAL)).collect()),
            ),
            Descriptor::Sampled(i, sampler) => {
                (vk::DescriptorType::COMBINED_IMAGE_SAMPLER, image(vec![image_info(i.view, sampler, sampled(i))]))
            }
            Descriptor::SampledView(i, view, sampler) => {
                (vk::DescriptorType::COMBINED_IMAGE_SAMPLER, image(vec![image_info(view, sampler, sampled(i))]))
            }
            Descriptor::Texture(view, sampler) => (
                vk::DescriptorType::COMBINED_IMAGE_SAMPLER,
                image(vec![image_info(view, sampler, vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL)]),
            ),
            Descriptor::Texels(view) => {
                texels.push([view.raw]);
                (vk::DescriptorType::STORAGE_TEXEL_BUFFER, Info::Texels(texels.len() - 1))
            }
        });
    }
    let writes: Vec<vk::WriteDescriptorSet> = kinds
        .iter()
        .enumerate()
        .map(|(binding, (kind, info))| {
            let write = vk::WriteDescriptorSet::default().dst_binding(binding as u32).descriptor_type(*kind);
            match *info {
                Info::Buffer(i) => write.buffer_info(&buffers[i]),
                Info::Image(i) => write.image_info(&images[i]),
                Info::Texels(i) => write.texel_buffer_view(&texels[i]),
            }
        })
        .collect();
    // SAFETY: cmd is recording; set `set` of the layout was created for push descriptors with
    // these bindings, and every buffer, view and sampler named is alive for the submission.
    unsafe { gpu.push_descriptor.cmd_push_descriptor_set(cmd, bind_point, layout, set, &writes) };
}

/// How many workgroups a compute dispatch runs.
#[derive(Clone, Copy)]
pub enum Groups<'a> {
    /// This many workgroups along x, y and z.
    Direct([u32; 3]),
    /// Read from `buffer` at `offset` (a VkDispatchIndirectCommand written on the GPU).
    Indirect(&'a crate::vk::Buffer, u64),
}

impl Groups<'_> {
    /// Enough `edge` x `edge` workgroups to cover a `width` x `height` image.
    pub fn covering(width: u32, height: u32, edge: u32) -> Self {
        Groups::Direct([width.div_ceil(edge), height.div_ceil(edge), 1])
    }
}

/// Records one compute dispatch of a pass whose set 0 is pushed: binds `pipeline`, pushes
/// `descriptors` and the `push` constants (if any), dispatches `groups`.
pub fn dispatch(
    gpu: &crate::vk::Gpu,
    cmd: vk::CommandBuffer,
    (pipeline, layout): (vk::Pipeline, vk::PipelineLayout),
    descriptors: &[Descriptor<'_>],
    push: &[u8],
    groups: Groups<'_>,
) {
    let device = &gpu.device;
    // SAFETY: cmd is recording outside a render pass; the pipeline was created with `layout`.
    unsafe { device.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::COMPUTE, pipeline) };
    push_descriptors(gpu, cmd, vk::PipelineBindPoint::COMPUTE, (layout, 0), descriptors);
    // SAFETY: the layout's push range covers `push` for the compute stage; an indirect buffer
    // was created with INDIRECT_BUFFER usage and holds the command at `offset`.
    unsafe {
        if !push.is_empty() {
            device.cmd_push_constants(cmd, layout, vk::ShaderStageFlags::COMPUTE, 0, push);
        }
        match groups {
            Groups::Direct([x, y, z]) => device.cmd_dispatch(cmd, x, y, z),
            Groups::Indirect(buffer, offset) => device.cmd_dispatch_indirect(cmd, buffer.raw, offset),
        }
    }
}

/// What a rasterising pass's pipeline draws the scene's vertices into.
pub(crate) struct RasterTargets<'a> {
    pub vertex: &'a [u8],
    /// Between the vertex and fragment stages, if any.
    pub geometry: Option<&'a [u8]>,
    pub fragment: &'a [u8],
    pub vertex_input: vk::PipelineVertexInputStateCreateInfo<'a>,
    pub color_formats: &'a [vk::Format],
    /// The depth attachment and its test (reverse depth: nearer is greater), or none.
    pub depth: Option<(vk::Format, vk::CompareOp)>,
    /// Specialization constants 0, 1, 2, ... of every stage.
    pub constants: &'a [u32],
}

/// A graphics pipeline drawing triangle lists into `targets` with dynamic rendering, a dynamic
/// viewport and scissor, no culling (surfaces are two-sided) and, with a depth attachment,
/// depth test + write.
pub(crate) fn raster_pipeline(
    gpu: &crate::vk::Gpu,
    layout: vk::PipelineLayout,
    targets: &RasterTargets<'_>,
) -> Result<vk::Pipeline> {
    let device = &gpu.device;
    let sources = [
        Some((vk::ShaderStageFlags::VERTEX, targets.vertex)),
        targets.geometry.map(|code| (vk::ShaderStageFlags::GEOMETRY, code)),
        Some((vk::ShaderStageFlags::FRAGMENT, targets.fragment)),
    ];
    for (_, code) in sources.iter().flatten() {
        check_shader(gpu, layout, code)?;
    }
    let mut modules = Vec::with_capacity(3);
    let destroy = |modules: &[(vk::ShaderStageFlags, vk::ShaderModule)]| {
        for &(_, module) in modules {
            // SAFETY: no pipeline creation uses the module any more.
            unsafe { device.destroy_shader_module(module, None) };
        }
    };
    for (stage, code) in sources.into_iter().flatten() {
        match shader_module(device, code) {
            Ok(module) => modules.push((stage, module)),
            Err(e) => {
                destroy(&modules);
                return Err(e);
            }
        }
    }
    let entries = specialization_entries(targets.constants);
    let specialization =
        vk::SpecializationInfo::default().map_entries(&entries).data(bytemuck::cast_slice(targets.constants));
    let stages: Vec<_> = modules
        .iter()
        .map(|&(stage, module)| {
            vk::PipelineShaderStageCreateInfo::default()
                .stage(stage)
                .module(module)
                .name(c"main")
                .specialization_info(&specialization)
        })
        .collect();
    let input_assembly =
        vk::PipelineInputAssemblyStateCreateInfo::default().topology(vk::PrimitiveTopology::TRIANGLE_LIST);
    let viewport = vk::PipelineViewportStateCreateInfo::default().viewport_count(1).scissor_count(1);
    let rasterization = vk::PipelineRasterizationStateCreateInfo::default()
        .polygon_mode(vk::PolygonMode::FILL)
        .cull_mode(vk::CullModeFlags::NONE)
        .front_face(vk::FrontFace::COUNTER_CLOCKWISE)
        .line_width(1.0);
    let multisample =
        vk::PipelineMultisampleStateCreateInfo::default().rasterization_samples(vk::SampleCountFlags::TYPE_1);
    let (depth_format, depth) = match targets.depth {
        Some((format, compare)) => (
            format,
            vk::PipelineDepthStencilStateCreateInfo::default()
                .depth_test_enable(true)
                .depth_write_enable(true)
                .depth_compare_op(compare),
        ),
        None => (vk::Format::UNDEFINED, vk::PipelineDepthStencilStateCreateInfo::default()),
    };
    let blend_attachments: Vec<vk::PipelineColorBlendAttachmentState> = targets
        .color_formats
        .iter()
        .map(|_| vk::PipelineColorBlendAttachmentState::default().color_write_mask(vk::ColorComponentFlags::RGBA))
        .collect();
    let blend = vk::PipelineColorBlendStateCreateInfo::default().attachments(&blend_attachments);
    let dynamic_states = [vk::DynamicState::VIEWPORT, vk::DynamicState::SCISSOR];
    let dynamic = vk::PipelineDynamicStateCreateInfo::default().dynamic_states(&dynamic_states);
    let mut rendering = vk::PipelineRenderingCreateInfo::default()
        .color_attachment_formats(targets.color_formats)
        .depth_attachment_format(depth_format);
    let info = vk::GraphicsPipelineCreateInfo::default()
        .stages(&stages)
        .vertex_input_state(&targets.vertex_input)
        .input_assembly_state(&input_assembly)
        .viewport_state(&viewport)
        .rasterization_state(&rasterization)
        .multisample_state(&multisample)
        .depth_stencil_state(&depth)
        .color_blend_state(&blend)
        .dynamic_state(&dynamic)
        .layout(layout)
        .push_next(&mut rendering);
    // SAFETY: every state struct and module referenced by info lives through the call.
    let pipelines = unsafe { device.create_graphics_pipelines(vk::PipelineCache::null(), &[info], None) };
    destroy(&modules);
    pipelines.map_err(|(_, result)| result).vk("vkCreateGraphicsPipelines").map(|p| p[0])
}

/// The pipelines, pipeline layouts and descriptor set layouts one pass creates, destroyed
/// together when the pass is dropped (also when its creation fails half-way).
pub(crate) struct PassObjects {
    gpu: std::sync::Arc<crate::vk::Gpu>,
    pipelines: Vec<vk::Pipeline>,
    layouts: Vec<vk::PipelineLayout>,
    set_layouts: Vec<vk::DescriptorSetLayout>,
}

impl PassObjects {
    pub(crate) fn new(gpu: &std::sync::Arc<crate::vk::Gpu>) -> Self {
        Self { gpu: gpu.clone(), pipelines: Vec::new(), layouts: Vec::new(), set_layouts: Vec::new() }
    }

    pub(crate) fn set_layout(
        &mut self,
        bindings: &[vk::DescriptorSetLayoutBinding<'_>],
    ) -> Result<vk::DescriptorSetLayout> {
        let layout = descriptor_set_layout(&self.gpu, bindings)?;
        self.set_layouts.push(layout);
        Ok(layout)
    }

    /// A set layout whose descriptors are pushed when a pass records.
    pub(crate) fn push_set_layout(
        &mut self,
        bindings: &[vk::DescriptorSetLayoutBinding<'_>],
    ) -> Result<vk::DescriptorSetLayout> {
        let info = vk::DescriptorSetLayoutCreateInfo::default()
            .flags(vk::DescriptorSetLayoutCreateFlags::PUSH_DESCRIPTOR_KHR)
            .bindings(bindings);
        // SAFETY: valid device and bindings; the device enabled VK_KHR_push_descriptor.
        let layout =
            unsafe { self.gpu.device.create_descriptor_set_layout(&info, None) }.vk("vkCreateDescriptorSetLayout")?;
        register_set_layout(&self.gpu, layout, bindings);
        self.set_layouts.push(layout);
        Ok(layout)
    }

    /// A pipeline layout over `sets` with `push_bytes` of compute push constants.
    pub(crate) fn compute_layout(
        &mut self,
        sets: &[vk::DescriptorSetLayout],
        push_bytes: u32,
    ) -> Result<vk::PipelineLayout> {
        self.layout(sets, vk::ShaderStageFlags::COMPUTE, push_bytes)
    }

    /// A pipeline layout over `sets` with `push_bytes` of push constants for `stages` (none when
    /// zero).
    pub(crate) fn layout(
        &mut self,
        sets: &[vk::DescriptorSetLayout],
        stages: vk::ShaderStageFlags,
        push_bytes: u32,
    ) -> Result<vk::PipelineLayout> {
        let push = [vk::PushConstantRange::default().stage_flags(stages).size(push_bytes)];
        let ranges: &[vk::PushConstantRange] = if push_bytes == 0 { &[] } else { &push };
        let layout = pipeline_layout(&self.gpu, sets, ranges)?;
        self.layouts.push(layout);
        Ok(layout)
    }

    /// A graphics pipeline (see [`raster_pipeline`]) owned by the pass.
    pub(crate) fn raster(&mut self, layout: vk::PipelineLayout, targets: &RasterTargets<'_>) -> Result<vk::Pipeline> {
        let pipeline = raster_pipeline(&self.gpu, layout, targets)?;
        self.pipelines.push(pipeline);
        Ok(pipeline)
    }

    pub(crate) fn compute(&mut self, layout: vk::PipelineLayout, spirv: &[u8]) -> Result<vk::Pipeline> {
        let pipeline = compute_pipeline(&self.gpu, layout, spirv)?;
        self.pipelines.push(pipeline);
        Ok(pipeline)
    }
}

impl Drop for PassObjects {
    fn drop(&mut self) {
        // SAFETY: the owning pass guarantees no submission using these objects is pending.
        unsafe {
            let device = &self.gpu.device;
            for &pipeline in &self.pipelines {
                device.destroy_pipeline(pipeline, None);
            }
            for &layout in &self.layouts {
                device.destroy_pipeline_layout(layout, None);
            }
            for &set_layout in &self.set_layouts {
                device.destroy_descriptor_set_layout(set_layout, None);
            }
        }
    }
}

/// Pipelines compiled the first time a pass records with a given key (the specialization
/// constants it needs) and kept until the pass is dropped. llvmpipe pays for every branch a shader
/// has, taken or not, so passes specialize their pipelines for what a recording needs, and only the
/// combinations a scene uses are ever compiled.
pub(crate) struct LazyPipelines<K> {
    gpu: std::sync::Arc<crate::vk::Gpu>,
    pipelines: std::sync::Mutex<std::collections::HashMap<K, vk::Pipeline>>,
}

impl<K: Copy + Eq + std::hash::Hash> LazyPipelines<K> {
    pub(crate) fn new(gpu: &std::sync::Arc<crate::vk::Gpu>) -> Self {
        Self { gpu: gpu.clone(), pipelines: Default::default() }
    }

    /// The pipeline of `key`, made by `create` the first time it is asked for.
    pub(crate) fn get(&self, key: K, create: impl FnOnce() -> Result<vk::Pipeline>) -> Result<vk::Pipeline> {
        // A panic elsewhere cannot leave the map half-updated: an entry is inserted whole.
        let mut pipelines = self.pipelines.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
        if let Some(&pipeline) = pipelines.get(&key) {
            return Ok(pipeline);
        }
        let pipeline = create()?;
        pipelines.insert(key, pipeline);
        Ok(pipeline)
    }
}

impl<K> Drop for LazyPipelines<K> {
    fn drop(&mut self) {
        let pipelines = self.pipelines.get_mut().unwrap_or_else(std::sync::PoisonError::into_inner);
        for (_, pipeline) in pipelines.drain() {
            // SAFETY: the owning pass guarantees no submission using its pipelines is pending.
            unsafe { self.gpu.device.destroy_pipeline(pipeline, None) };
        }
    }
}

/// Records one compute dispatch of `groups` workgroups (after binding `pipeline`, `sets` and
/// `push`), submits it and waits until the host can read what it wrote. For tools and tests
/// that cast rays or probe a structure; frames record their dispatches themselves.
pub(crate) fn dispatch_and_wait(
    gpu: &crate::vk::Gpu,
    (pipeline, layout): (vk::Pipeline, vk::PipelineLayout),
    sets: &[vk::DescriptorSet],
    push: &[u8],
    groups: u32,
) -> Result<()> {
    let device = &gpu.device;
    gpu.submit_and_wait(|cmd| {
        // SAFETY: cmd is recording; the pipeline, layout and sets belong together.
        unsafe {
            device.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::COMPUTE, pipeline);
            device.cmd_bind_descriptor_sets(cmd, vk::PipelineBindPoint::COMPUTE, layout, 0, sets, &[]);
            device.cmd_push_constants(cmd, layout, vk::ShaderStageFlags::COMPUTE, 0, push);
            device.cmd_dispatch(cmd, groups, 1, 1);
        }
        crate::vk::barrier::memory(
            device,
            cmd,
            (vk::PipelineStageFlags2::COMPUTE_SHADER, vk::AccessFlags2::SHADER_STORAGE_WRITE),
            (vk::PipelineStageFlags2::HOST, vk::AccessFlags2::HOST_READ),
        );
        Ok(())
    })
}
