//! A minimal host engine: its own Vulkan instance (with the validation layer and its own
//! counting messenger), device, queue, `gpu-allocator` and offscreen target, and its own
//! G-buffer raster pass. voxgi gets the engine's G-buffer images and display target through
//! `Image::from_raw`, and records voxelization, light injection, filtering and cone tracing
//! into the engine's command buffer; the engine then copies voxgi's output out.

use std::error::Error;
use std::ffi::{CStr, c_void};
use std::sync::atomic::{AtomicU32, Ordering};
use std::sync::{Arc, Mutex};

use ash::vk;
use glam::{Mat3, Vec3};
use gpu_allocator::MemoryLocation;
use gpu_allocator::vulkan::{Allocation, AllocationCreateDesc, AllocationScheme, Allocator, AllocatorCreateDesc};
use voxgi::gi::{
    FrameTargets, GiRenderer, RenderSettings, SceneLighting, VoxelBuilders, VoxelScene, VoxelSettings, radiance_scale,
    view_projection,
};
use voxgi::passes::gbuffer::{BASE_FORMAT, DEPTH_FORMAT, EMISSION_FORMAT, GBuffer, MATERIAL_FORMAT, NORMAL_FORMAT};
use voxgi::scene::{Camera, Scene};
use voxgi::vk::{Gpu, GpuDesc, ImageDesc, PassList, Profiler};

pub type Failure = Box<dyn Error>;

/// What the engine renders.
pub struct HostOptions {
    pub width: u32,
    pub height: u32,
    /// Frames rendered; the last one is read back.
    pub frames: u32,
    /// Re-voxelize the scene in every frame's command buffer (as a scene that changes would),
    /// not only in the first.
    pub revoxelize_every_frame: bool,
}

/// The last frame, read back, and what the engine observed.
pub struct HostFrame {
    pub width: u32,
    pub height: u32,
    /// RGBA8, rows top to bottom: voxgi's display output.
    pub rgba: Vec<u8>,
    /// Passes voxgi recorded into the engine's last command buffer.
    pub recorded: Vec<String>,
    /// Errors the engine's own validation messenger counted.
    pub validation_errors: u32,
    pub device: String,
}

/// One vertex of the engine's own mesh format: everything its G-buffer pass writes.
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct HostVertex {
    position: [f32; 3],
    normal: [f32; 3],
    base: [f32; 3],
    material: [f32; 2],
    emission: [f32; 3],
}

/// The engine's push constants; twin of `Camera` in gbuffer.vert / gbuffer.frag.
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct CameraPush {
    view_proj: [[f32; 4]; 4],
    /// xyz: the eye; w: the radiance scale voxgi stores emission with.
    position: [f32; 4],
}

const VERTEX_SHADER: &[u8] = include_bytes!(concat!(env!("OUT_DIR"), "/examples/host_engine/gbuffer.vert.spv"));
const FRAGMENT_SHADER: &[u8] = include_bytes!(concat!(env!("OUT_DIR"), "/examples/host_engine/gbuffer.frag.spv"));
const VALIDATION_LAYER: &CStr = c"VK_LAYER_KHRONOS_validation";

unsafe extern "system" fn count_errors(
    severity: vk::DebugUtilsMessageSeverityFlagsEXT,
    _types: vk::DebugUtilsMessageTypeFlagsEXT,
    data: *const vk::DebugUtilsMessengerCallbackDataEXT<'_>,
    user_data: *mut c_void,
) -> vk::Bool32 {
    if severity.contains(vk::DebugUtilsMessageSeverityFlagsEXT::ERROR) {
        // SAFETY: user_data is the engine's counter, alive as long as the messenger.
        unsafe { &*(user_data as *const AtomicU32) }.fetch_add(1, Ordering::SeqCst);
        // SAFETY: the layer passes valid callback data for the duration of the call.
        if let Some(message) = unsafe { data.as_ref().and_then(|d| d.message_as_c_str()) } {
            eprintln!("[host engine: validation error] {}", message.to_string_lossy());
        }
    }
    vk::FALSE
}

/// The engine's Vulkan objects, destroyed in reverse order in `Drop`.
struct Vulkan {
    _entry: ash::Entry,
    instance: ash::Instance,
    debug_utils: ash::ext::debug_utils::Instance,
    messenger: vk::DebugUtilsMessengerEXT,
    errors: Box<AtomicU32>,
    physical_device: vk::PhysicalDevice,
    device: ash::Device,
    queue: vk::Queue,
    family: u32,
    allocator: Option<Arc<Mutex<Allocator>>>,
}

impl Vulkan {
    fn new() -> Result<Self, Failure> {
        // SAFETY: loads the system Vulkan loader.
        let entry = unsafe { ash::Entry::load() }?;
        let app = vk::ApplicationInfo::default().application_name(c"host engine").api_version(vk::API_VERSION_1_3);
        let layers = [VALIDATION_LAYER.as_ptr()];
        let extensions = [ash::ext::debug_utils::NAME.as_ptr()];
        let errors = Box::new(AtomicU32::new(0));
        let messenger_info = vk::DebugUtilsMessengerCreateInfoEXT::default()
            .message_severity(vk::DebugUtilsMessageSeverityFlagsEXT::ERROR)
            .message_type(
                vk::DebugUtilsMessageTypeFlagsEXT::GENERAL
                    | vk::DebugUtilsMessageTypeFlagsEXT::VALIDATION
                    | vk::DebugUtilsMessageTypeFlagsEXT::PERFORMANCE,
            )
            .pfn_user_callback(Some(count_errors))
            .user_data(&*errors as *const AtomicU32 as *mut c_void);
        let info = vk::InstanceCreateInfo::default()
            .application_info(&app)
            .enabled_layer_names(&layers)
            .enabled_extension_names(&extensions);
        // SAFETY: valid create info (the engine requires the validation layer).
        let instance = unsafe { entry.create_instance(&info, None) }?;
        let debug_utils = ash::ext::debug_utils::Instance::new(&entry, &instance);
        // SAFETY: the instance enabled VK_EXT_debug_utils; `errors` outlives the messenger.
        let messenger = unsafe { debug_utils.create_debug_utils_messenger(&messenger_info, None) }?;

        // The engine picks a device that has what voxgi needs, and a graphics + compute queue.
        // SAFETY: plain queries on a valid instance.
        let devices = unsafe { instance.enumerate_physical_devices() }?;
        let (physical_device, family) = devices
            .into_iter()
            .filter(|&d| voxgi::vk::missing_requirements(&instance, d).is_empty())
            .find_map(|d| {
                // SAFETY: d comes from this instance.
                let families = unsafe { instance.get_physical_device_queue_family_properties(d) };
                let graphics_compute = vk::QueueFlags::GRAPHICS | vk::QueueFlags::COMPUTE;
                families.iter().position(|f| f.queue_flags.contains(graphics_compute)).map(|i| (d, i as u32))
            })
            .ok_or("no device has what voxgi needs")?;
        let priorities = [1.0];
        let queues = [vk::DeviceQueueCreateInfo::default().queue_family_index(family).queue_priorities(&priorities)];
        let features = voxgi::vk::required_device_features();
        let mut vulkan12 = voxgi::vk::required_vulkan12_features();
        let mut vulkan13 = vk::PhysicalDeviceVulkan13Features::default().synchronization2(true).dynamic_rendering(true);
        let device_extensions: Vec<*const i8> =
            voxgi::vk::REQUIRED_DEVICE_EXTENSIONS.iter().map(|name| name.as_ptr()).collect();
        let device_info = vk::DeviceCreateInfo::default()
            .queue_create_infos(&queues)
            .enabled_features(&features)
            .enabled_extension_names(&device_extensions)
            .push_next(&mut vulkan12)
            .push_next(&mut vulkan13);
        // SAFETY: the physical device supports everything requested (missing_requirements).
        let device = unsafe { instance.create_device(physical_device, &device_info, None) }?;
        // SAFETY: one queue of this family was requested.
        let queue = unsafe { device.get_device_queue(family, 0) };
        let allocator = Allocator::new(&AllocatorCreateDesc {
            instance: instance.clone(),
            device: device.clone(),
            physical_device,
            debug_settings: Default::default(),
            buffer_device_address: true,
            allocation_sizes: Default::default(),
        })?;
        Ok(Self {
            _entry: entry,
            instance,
            debug_utils,
            messenger,
            errors,
            physical_device,
            device,
            queue,
            family,
            allocator: Some(Arc::new(Mutex::new(allocator))),
        })
    }

    fn allocator(&self) -> &Arc<Mutex<Allocator>> {
        self.allocator.as_ref().expect("kept until Drop")
    }
}

impl Drop for Vulkan {
    fn drop(&mut self) {
        // SAFETY: every object the engine and voxgi made on the device is gone by now (the
        // engine drops voxgi's objects and its own images first); the allocator frees its
        // blocks before the device is destroyed.
        unsafe {
            let _ = self.device.device_wait_idle();
            drop(self.allocator.take());
            self.device.destroy_device(None);
            self.debug_utils.destroy_debug_utils_messenger(self.messenger, None);
            self.instance.destroy_instance(None);
        }
    }
}

/// An image of the engine's, from its own allocator.
struct HostImage {
    raw: vk::Image,
    view: vk::ImageView,
    allocation: Option<Allocation>,
    desc: ImageDesc,
}

impl HostImage {
    fn new(vulkan: &Vulkan, name: &str, desc: ImageDesc) -> Result<Self, Failure> {
        let device = &vulkan.device;
        let info = vk::ImageCreateInfo::default()
            .image_type(vk::ImageType::TYPE_2D)
            .format(desc.format)
            .extent(desc.extent)
            .mip_levels(1)
            .array_layers(1)
            .samples(vk::SampleCountFlags::TYPE_1)
            .tiling(vk::ImageTiling::OPTIMAL)
            .usage(desc.usage)
            .initial_layout(vk::ImageLayout::UNDEFINED);
        // SAFETY: valid device and create info; destroyed in `destroy`.
        let raw = unsafe { device.create_image(&info, None) }?;
        // SAFETY: raw belongs to this device.
        let requirements = unsafe { device.get_image_memory_requirements(raw) };
        let allocation = vulkan.allocator().lock().map_err(|_| "allocator lock")?.allocate(&AllocationCreateDesc {
            name,
            requirements,
            location: MemoryLocation::GpuOnly,
            linear: false,
            allocation_scheme: AllocationScheme::GpuAllocatorManaged,
        })?;
        // SAFETY: the allocation satisfies the image's requirements.
        unsafe { device.bind_image_memory(raw, allocation.memory(), allocation.offset()) }?;
        let aspect =
            if desc.format == DEPTH_FORMAT { vk::ImageAspectFlags::DEPTH } else { vk::ImageAspectFlags::COLOR };
        let view_info = vk::ImageViewCreateInfo::default()
            .image(raw)
            .view_type(vk::ImageViewType::TYPE_2D)
            .format(desc.format)
            .subresource_range(vk::ImageSubresourceRange::default().aspect_mask(aspect).level_count(1).layer_count(1));
        // SAFETY: the image is bound; destroyed in `destroy`.
        let view = unsafe { device.create_image_view(&view_info, None) }?;
        Ok(Self { raw, view, allocation: Some(allocation), desc })
    }

    /// voxgi's view of the image: it tracks the layout, never destroys it.
    fn for_voxgi(&self, gpu: &Arc<Gpu>) -> voxgi::vk::Image {
        // SAFETY: raw and view are this device's, made with `desc`, still UNDEFINED, and
        // destroyed only after every voxgi object and submission that uses them is gone.
        unsafe { voxgi::vk::Image::from_raw(gpu, self.raw, self.view, &self.desc, vk::ImageLayout::UNDEFINED) }
    }

    fn destroy(&mut self, vulkan: &Vulkan) {
        // SAFETY: the device is idle and voxgi's wrappers are dropped.
        unsafe {
            vulkan.device.destroy_image_view(self.view, None);
            vulkan.device.destroy_image(self.raw, None);
        }
        if let (Some(allocation), Ok(mut allocator)) = (self.allocation.take(), vulkan.allocator().lock()) {
            let _ = allocator.free(allocation);
        }
    }
}

/// A host-visible buffer of the engine's.
struct HostBuffer {
    raw: vk::Buffer,
    allocation: Option<Allocation>,
}

impl HostBuffer {
    fn new(
        vulkan: &Vulkan,
        name: &str,
        size: u64,
        usage: vk::BufferUsageFlags,
        location: MemoryLocation,
    ) -> Result<Self, Failure> {
        let info = vk::BufferCreateInfo::default().size(size).usage(usage);
        // SAFETY: valid device and create info; destroyed in `destroy`.
        let raw = unsafe { vulkan.device.create_buffer(&info, None) }?;
        // SAFETY: raw belongs to this device.
        let requirements = unsafe { vulkan.device.get_buffer_memory_requirements(raw) };
        let allocation = vulkan.allocator().lock().map_err(|_| "allocator lock")?.allocate(&AllocationCreateDesc {
            name,
            requirements,
            location,
            linear: true,
            allocation_scheme: AllocationScheme::GpuAllocatorManaged,
        })?;
        // SAFETY: the allocation satisfies the buffer's requirements.
        unsafe { vulkan.device.bind_buffer_memory(raw, allocation.memory(), allocation.offset()) }?;
        Ok(Self { raw, allocation: Some(allocation) })
    }

    fn bytes(&mut self) -> &mut [u8] {
        self.allocation.as_mut().and_then(|a| a.mapped_slice_mut()).expect("host-visible")
    }

    fn destroy(&mut self, vulkan: &Vulkan) {
        // SAFETY: the device is idle.
        unsafe { vulkan.device.destroy_buffer(self.raw, None) };
        if let (Some(allocation), Ok(mut allocator)) = (self.allocation.take(), vulkan.allocator().lock()) {
            let _ = allocator.free(allocation);
        }
    }
}

/// The engine's mesh: the scene's triangles in world space with their material values.
fn host_vertices(scene: &Scene) -> Vec<HostVertex> {
    let mut vertices = Vec::new();
    for instance in &scene.instances {
        let normal_matrix = Mat3::from_mat4(instance.transform).inverse().transpose();
        for primitive in &scene.meshes[instance.mesh].primitives {
            let material = &scene.materials[primitive.material];
            for &index in &primitive.indices {
                let v = primitive.vertices[index as usize];
                let position = instance.transform.transform_point3(Vec3::from(v.position));
                let normal = (normal_matrix * Vec3::from(v.normal)).normalize_or_zero();
                vertices.push(HostVertex {
                    position: position.to_array(),
                    normal: normal.to_array(),
                    base: material.base_color.truncate().to_array(),
                    material: [material.metallic, material.roughness],
                    emission: material.emissive.to_array(),
                });
            }
        }
    }
    vertices
}

/// The engine's G-buffer pipeline: dynamic rendering into voxgi's G-buffer formats.
fn gbuffer_pipeline(
    device: &ash::Device,
) -> Result<(vk::PipelineLayout, vk::Pipeline, [vk::ShaderModule; 2]), Failure> {
    let module = |bytes: &[u8]| -> Result<vk::ShaderModule, Failure> {
        let words = ash::util::read_spv(&mut std::io::Cursor::new(bytes))?;
        // SAFETY: valid SPIR-V compiled by the build script.
        Ok(unsafe { device.create_shader_module(&vk::ShaderModuleCreateInfo::default().code(&words), None) }?)
    };
    let modules = [module(VERTEX_SHADER)?, module(FRAGMENT_SHADER)?];
    let push = [vk::PushConstantRange::default()
        .stage_flags(vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT)
        .size(size_of::<CameraPush>() as u32)];
    // SAFETY: valid create info.
    let layout = unsafe {
        device.create_pipeline_layout(&vk::PipelineLayoutCreateInfo::default().push_constant_ranges(&push), None)
    }?;
    let stages = [
        vk::PipelineShaderStageCreateInfo::default()
            .stage(vk::ShaderStageFlags::VERTEX)
            .module(modules[0])
            .name(c"main"),
        vk::PipelineShaderStageCreateInfo::default()
            .stage(vk::ShaderStageFlags::FRAGMENT)
            .module(modules[1])
            .name(c"main"),
    ];
    let binding = [vk::VertexInputBindingDescription::default().stride(size_of::<HostVertex>() as u32)];
    let attribute = |location: u32, format, offset: usize| {
        vk::VertexInputAttributeDescription::default().location(location).format(format).offset(offset as u32)
    };
    let f3 = vk::Format::R32G32B32_SFLOAT;
    let attributes = [
        attribute(0, f3, std::mem::offset_of!(HostVertex, position)),
        attribute(1, f3, std::mem::offset_of!(HostVertex, normal)),
        attribute(2, f3, std::mem::offset_of!(HostVertex, base)),
        attribute(3, vk::Format::R32G32_SFLOAT, std::mem::offset_of!(HostVertex, material)),
        attribute(4, f3, std::mem::offset_of!(HostVertex, emission)),
    ];
    let vertex_input = vk::PipelineVertexInputStateCreateInfo::default()
        .vertex_binding_descriptions(&binding)
        .vertex_attribute_descriptions(&attributes);
    let assembly = vk::PipelineInputAssemblyStateCreateInfo::default().topology(vk::PrimitiveTopology::TRIANGLE_LIST);
    let viewport = vk::PipelineViewportStateCreateInfo::default().viewport_count(1).scissor_count(1);
    let raster = vk::PipelineRasterizationStateCreateInfo::default()
        .polygon_mode(vk::PolygonMode::FILL)
        .cull_mode(vk::CullModeFlags::NONE)
        .line_width(1.0);
    let multisample =
        vk::PipelineMultisampleStateCreateInfo::default().rasterization_samples(vk::SampleCountFlags::TYPE_1);
    // Reverse-Z, as voxgi's camera matrix produces: nearer is greater.
    let depth = vk::PipelineDepthStencilStateCreateInfo::default()
        .depth_test_enable(true)
        .depth_write_enable(true)
        .depth_compare_op(vk::CompareOp::GREATER);
    let blend_attachments =
        [vk::PipelineColorBlendAttachmentState::default().color_write_mask(vk::ColorComponentFlags::RGBA); 4];
    let blend = vk::PipelineColorBlendStateCreateInfo::default().attachments(&blend_attachments);
    let dynamic_states = [vk::DynamicState::VIEWPORT, vk::DynamicState::SCISSOR];
    let dynamic = vk::PipelineDynamicStateCreateInfo::default().dynamic_states(&dynamic_states);
    let colour_formats = [NORMAL_FORMAT, BASE_FORMAT, MATERIAL_FORMAT, EMISSION_FORMAT];
    let mut rendering = vk::PipelineRenderingCreateInfo::default()
        .color_attachment_formats(&colour_formats)
        .depth_attachment_format(DEPTH_FORMAT);
    let info = vk::GraphicsPipelineCreateInfo::default()
        .stages(&stages)
        .vertex_input_state(&vertex_input)
        .input_assembly_state(&assembly)
        .viewport_state(&viewport)
        .rasterization_state(&raster)
        .multisample_state(&multisample)
        .depth_stencil_state(&depth)
        .color_blend_state(&blend)
        .dynamic_state(&dynamic)
        .layout(layout)
        .push_next(&mut rendering);
    // SAFETY: every pointer in `info` lives through the call.
    let pipeline =
        unsafe { device.create_graphics_pipelines(vk::PipelineCache::null(), &[info], None) }.map_err(|(_, e)| e)?[0];
    Ok((layout, pipeline, modules))
}

/// Renders `options.frames` frames of voxgi's Cornell box with the engine's own G-buffer and
/// voxgi's GI, and reads the last back.
pub fn run(options: &HostOptions) -> Result<HostFrame, Failure> {
    let vulkan = Vulkan::new()?;
    // SAFETY: the device was created from this instance with voxgi's requirements; the engine
    // keeps every handle alive until voxgi's objects (which hold the Gpu) are dropped below.
    let gpu = Arc::new(unsafe {
        Gpu::from_raw(GpuDesc {
            instance: vulkan.instance.clone(),
            physical_device: vulkan.physical_device,
            device: vulkan.device.clone(),
            queue: vulkan.queue,
            queue_family_index: vulkan.family,
            allocator: vulkan.allocator().clone(),
            debug_utils: Some(ash::ext::debug_utils::Device::new(&vulkan.instance, &vulkan.device)),
        })
    }?);
    let device = &vulkan.device;
    let (width, height) = (options.width, options.height);
    let attachment = |format, usage| ImageDesc::image_2d(width, height, format, usage | vk::ImageUsageFlags::SAMPLED);
    let colour = vk::ImageUsageFlags::COLOR_ATTACHMENT;
    let mut images = [
        HostImage::new(&vulkan, "host depth", attachment(DEPTH_FORMAT, vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT))?,
        HostImage::new(&vulkan, "host normal", attachment(NORMAL_FORMAT, colour))?,
        HostImage::new(&vulkan, "host base colour", attachment(BASE_FORMAT, colour))?,
        HostImage::new(&vulkan, "host material", attachment(MATERIAL_FORMAT, colour))?,
        HostImage::new(&vulkan, "host emission", attachment(EMISSION_FORMAT, colour))?,
        HostImage::new(
            &vulkan,
            "host output",
            ImageDesc::image_2d(
                width,
                height,
                voxgi::gi::DISPLAY_FORMAT,
                vk::ImageUsageFlags::STORAGE | vk::ImageUsageFlags::TRANSFER_SRC,
            ),
        )?,
    ];
    let scene = voxgi::scene::cornell::cornell_box();
    let vertices = host_vertices(&scene);
    let vertex_bytes: &[u8] = bytemuck::cast_slice(&vertices);
    let mut vertex_buffer = HostBuffer::new(
        &vulkan,
        "host vertices",
        vertex_bytes.len() as u64,
        vk::BufferUsageFlags::VERTEX_BUFFER,
        MemoryLocation::CpuToGpu,
    )?;
    vertex_buffer.bytes()[..vertex_bytes.len()].copy_from_slice(vertex_bytes);
    let pixels = u64::from(width) * u64::from(height);
    let mut readback = HostBuffer::new(
        &vulkan,
        "host readback",
        pixels * 4,
        vk::BufferUsageFlags::TRANSFER_DST,
        MemoryLocation::GpuToCpu,
    )?;
    let (layout, pipeline, modules) = gbuffer_pipeline(device)?;
    // SAFETY: valid device; destroyed at the end.
    let pool = unsafe {
        device.create_command_pool(
            &vk::CommandPoolCreateInfo::default()
                .queue_family_index(vulkan.family)
                .flags(vk::CommandPoolCreateFlags::RESET_COMMAND_BUFFER),
            None,
        )
    }?;
    // SAFETY: the pool was just created.
    let cmd = unsafe {
        device.allocate_command_buffers(
            &vk::CommandBufferAllocateInfo::default().command_pool(pool).command_buffer_count(1),
        )
    }?[0];
    // SAFETY: valid device; destroyed at the end.
    let fence = unsafe { device.create_fence(&vk::FenceCreateInfo::default(), None) }?;

    let result = (|| -> Result<HostFrame, Failure> {
        // voxgi: pipelines, the static structure (a load-time step that submits on the queue
        // the engine gave it) and per-frame targets that are the engine's own images.
        let builders = VoxelBuilders::new(&gpu)?;
        // The frames record the build again into the engine's command buffer, which needs the
        // octree's build scratch kept.
        let voxel_settings = VoxelSettings { keep_build_scratch: true, ..VoxelSettings::default() };
        let voxel_scene = VoxelScene::build(&gpu, &builders, &scene, &voxel_settings)?;
        let mut lighting = SceneLighting::default();
        let renderer = GiRenderer::new(&gpu)?;
        let mut frame = FrameTargets::new(&gpu)?;
        let wrapped: Vec<voxgi::vk::Image> = images.iter().map(|image| image.for_voxgi(&gpu)).collect();
        let mut wrapped = wrapped.into_iter();
        let mut next = || wrapped.next().ok_or("six images");
        let gbuffer = GBuffer::from_images(&gpu, next()?, next()?, next()?, next()?, Some(next()?))?;
        frame.use_engine_gbuffer(gbuffer);
        frame.use_engine_display(next()?)?;
        let mut profiler = Profiler::new(&gpu)?;
        let settings = RenderSettings { width, height, ..Default::default() };
        let camera = Camera::framing(&scene.bounds(), 45f32.to_radians(), width as f32 / height as f32);
        renderer.check(&camera, &settings)?;
        let push = CameraPush {
            view_proj: view_projection(&voxel_scene, &camera, width, height).to_cols_array_2d(),
            position: camera.position.extend(radiance_scale(&voxel_scene, &settings)).to_array(),
        };
        let mut recorded = Vec::new();
        for index in 0..options.frames {
            // SAFETY: the last submission of `cmd` completed (waited on below).
            unsafe {
                device.begin_command_buffer(
                    cmd,
                    &vk::CommandBufferBeginInfo::default().flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT),
                )?;
            }
            let gbuffer = frame.gbuffer.as_ref().ok_or("the engine's G-buffer")?;
            record_host_gbuffer(
                device,
                cmd,
                gbuffer,
                (pipeline, layout),
                vertex_buffer.raw,
                vertices.len() as u32,
                &push,
            );
            // The engine's pass left its attachments in these layouts; voxgi transitions from there.
            gbuffer.depth.assume_layout(vk::ImageLayout::DEPTH_ATTACHMENT_OPTIMAL);
            for image in gbuffer.colour_targets() {
                image.assume_layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL);
            }
            profiler.reset(cmd);
            let mut list = PassList::new(&gpu, cmd, &mut profiler);
            if index == 0 || options.revoxelize_every_frame {
                voxel_scene.record_build(&mut list, &builders)?;
                lighting.invalidate();
            }
            renderer.record_frame(&mut list, &voxel_scene, &mut lighting, &mut frame, &camera, &settings)?;
            let passes = list.finish();
            recorded = passes.iter().filter(|p| p.skipped.is_none()).map(|p| p.name.clone()).collect();
            let display = frame.display.as_ref().ok_or("the engine's output")?;
            record_readback(device, cmd, display.raw, readback.raw, (width, height));
            // SAFETY: recording ends; the submission is waited on before anything it uses changes.
            unsafe {
                device.end_command_buffer(cmd)?;
                let buffers = [cmd];
                device.queue_submit(vulkan.queue, &[vk::SubmitInfo::default().command_buffers(&buffers)], fence)?;
                device.wait_for_fences(&[fence], true, u64::MAX)?;
                device.reset_fences(&[fence])?;
            }
        }
        Ok(HostFrame {
            width,
            height,
            rgba: readback.bytes()[..(pixels * 4) as usize].to_vec(),
            recorded,
            validation_errors: 0,
            device: gpu.device_name(),
        })
    })();
    // SAFETY: everything submitted completed; voxgi's objects were dropped with the closure.
    unsafe {
        let _ = device.device_wait_idle();
        device.destroy_fence(fence, None);
        device.destroy_command_pool(pool, None);
        device.destroy_pipeline(pipeline, None);
        device.destroy_pipeline_layout(layout, None);
        for module in modules {
            device.destroy_shader_module(module, None);
        }
    }
    drop(gpu);
    for image in &mut images {
        image.destroy(&vulkan);
    }
    vertex_buffer.destroy(&vulkan);
    readback.destroy(&vulkan);
    let errors = vulkan.errors.load(Ordering::SeqCst);
    result.map(|frame| HostFrame { validation_errors: errors, ..frame })
}

/// The engine's own G-buffer pass: clear, draw its mesh with voxgi's camera matrix.
fn record_host_gbuffer(
    device: &ash::Device,
    cmd: vk::CommandBuffer,
    gbuffer: &GBuffer,
    (pipeline, layout): (vk::Pipeline, vk::PipelineLayout),
    vertices: vk::Buffer,
    vertex_count: u32,
    push: &CameraPush,
) {
    use vk::AccessFlags2 as A;
    use vk::PipelineStageFlags2 as S;
    // Whatever voxgi did with the images last frame (sampled them) is done before they are
    // rendered into again; their old contents are discarded.
    let to_attachment = |image: &voxgi::vk::Image, depth: bool| {
        let (aspect, layout, stage, access) = if depth {
            (
                vk::ImageAspectFlags::DEPTH,
                vk::ImageLayout::DEPTH_ATTACHMENT_OPTIMAL,
                S::EARLY_FRAGMENT_TESTS | S::LATE_FRAGMENT_TESTS,
                A::DEPTH_STENCIL_ATTACHMENT_READ | A::DEPTH_STENCIL_ATTACHMENT_WRITE,
            )
        } else {
            (
                vk::ImageAspectFlags::COLOR,
                vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
                S::COLOR_ATTACHMENT_OUTPUT,
                A::COLOR_ATTACHMENT_WRITE,
            )
        };
        vk::ImageMemoryBarrier2::default()
            .src_stage_mask(S::ALL_COMMANDS)
            .src_access_mask(A::NONE)
            .dst_stage_mask(stage)
            .dst_access_mask(access)
            .old_layout(vk::ImageLayout::UNDEFINED)
            .new_layout(layout)
            .image(image.raw)
            .subresource_range(vk::ImageSubresourceRange::default().aspect_mask(aspect).level_count(1).layer_count(1))
    };
    let mut barriers = vec![to_attachment(&gbuffer.depth, true)];
    barriers.extend(gbuffer.colour_targets().map(|image| to_attachment(image, false)));
    let extent = vk::Extent2D { width: gbuffer.width, height: gbuffer.height };
    let colour = |image: &voxgi::vk::Image| {
        vk::RenderingAttachmentInfo::default()
            .image_view(image.view)
            .image_layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL)
            .load_op(vk::AttachmentLoadOp::CLEAR)
            .store_op(vk::AttachmentStoreOp::STORE)
            .clear_value(vk::ClearValue { color: vk::ClearColorValue { float32: [0.0; 4] } })
    };
    let colours: Vec<_> = gbuffer.colour_targets().map(colour).collect();
    // Reverse-Z: the far clear is 0.
    let depth = vk::RenderingAttachmentInfo::default()
        .image_view(gbuffer.depth.view)
        .image_layout(vk::ImageLayout::DEPTH_ATTACHMENT_OPTIMAL)
        .load_op(vk::AttachmentLoadOp::CLEAR)
        .store_op(vk::AttachmentStoreOp::STORE)
        .clear_value(vk::ClearValue { depth_stencil: vk::ClearDepthStencilValue { depth: 0.0, stencil: 0 } });
    let rendering = vk::RenderingInfo::default()
        .render_area(extent.into())
        .layer_count(1)
        .color_attachments(&colours)
        .depth_attachment(&depth);
    let viewport =
        vk::Viewport { width: extent.width as f32, height: extent.height as f32, max_depth: 1.0, ..Default::default() };
    // SAFETY: cmd is recording outside a render pass; every handle is alive for the frame.
    unsafe {
        device.cmd_pipeline_barrier2(cmd, &vk::DependencyInfo::default().image_memory_barriers(&barriers));
        device.cmd_begin_rendering(cmd, &rendering);
        device.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::GRAPHICS, pipeline);
        device.cmd_set_viewport(cmd, 0, &[viewport]);
        device.cmd_set_scissor(cmd, 0, &[extent.into()]);
        device.cmd_push_constants(
            cmd,
            layout,
            vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT,
            0,
            bytemuck::bytes_of(push),
        );
        device.cmd_bind_vertex_buffers(cmd, 0, &[vertices], &[0]);
        device.cmd_draw(cmd, vertex_count, 1, 0, 0);
        device.cmd_end_rendering(cmd);
    }
}

/// Copies voxgi's display output (left in GENERAL by its compute composite) into `buffer`.
fn record_readback(
    device: &ash::Device,
    cmd: vk::CommandBuffer,
    image: vk::Image,
    buffer: vk::Buffer,
    (width, height): (u32, u32),
) {
    use vk::AccessFlags2 as A;
    use vk::PipelineStageFlags2 as S;
    let range =
        vk::ImageSubresourceRange::default().aspect_mask(vk::ImageAspectFlags::COLOR).level_count(1).layer_count(1);
    let before = [vk::ImageMemoryBarrier2::default()
        .src_stage_mask(S::COMPUTE_SHADER)
        .src_access_mask(A::SHADER_STORAGE_WRITE)
        .dst_stage_mask(S::COPY)
        .dst_access_mask(A::TRANSFER_READ)
        .old_layout(vk::ImageLayout::GENERAL)
        .new_layout(vk::ImageLayout::GENERAL)
        .image(image)
        .subresource_range(range)];
    let after = [vk::MemoryBarrier2::default()
        .src_stage_mask(S::COPY)
        .src_access_mask(A::TRANSFER_WRITE)
        .dst_stage_mask(S::HOST)
        .dst_access_mask(A::HOST_READ)];
    let copy = vk::BufferImageCopy::default()
        .image_subresource(
            vk::ImageSubresourceLayers::default().aspect_mask(vk::ImageAspectFlags::COLOR).layer_count(1),
        )
        .image_extent(vk::Extent3D { width, height, depth: 1 });
    // SAFETY: cmd is recording; the image is in GENERAL and the buffer holds width x height texels.
    unsafe {
        device.cmd_pipeline_barrier2(cmd, &vk::DependencyInfo::default().image_memory_barriers(&before));
        device.cmd_copy_image_to_buffer(cmd, image, vk::ImageLayout::GENERAL, buffer, &[copy]);
        device.cmd_pipeline_barrier2(cmd, &vk::DependencyInfo::default().memory_barriers(&after));
    }
}
