//! voxgi inside someone else's renderer: the test creates its own instance, device, queue,
//! allocator and command buffer without voxgi's Context, hands them to `Gpu::from_raw`, records
//! the voxelizer and then a GI frame into its own command buffer, submits them itself, and tears
//! down in its own order.

mod common;

use std::ffi::c_void;
use std::sync::atomic::{AtomicU32, Ordering};
use std::sync::{Arc, Mutex};

use ash::vk;
use gpu_allocator::vulkan::{Allocator, AllocatorCreateDesc};
use voxgi::gi::{FrameTargets, GiRenderer, RenderSettings, SceneLighting, VoxelBuilders, VoxelScene, VoxelSettings};
use voxgi::grid::Grid;
use voxgi::passes::voxelize::{Attributes, VoxelGrid, VoxelMode, Voxelizer};
use voxgi::scene::{Camera, GpuScene};
use voxgi::vk::{
    Gpu, GpuDesc, PassList, Profiler, REQUIRED_DEVICE_EXTENSIONS, required_device_features, required_vulkan12_features,
};

static ENGINE_VALIDATION_ERRORS: AtomicU32 = AtomicU32::new(0);

unsafe extern "system" fn engine_messenger(
    severity: vk::DebugUtilsMessageSeverityFlagsEXT,
    _: vk::DebugUtilsMessageTypeFlagsEXT,
    data: *const vk::DebugUtilsMessengerCallbackDataEXT<'_>,
    _: *mut c_void,
) -> vk::Bool32 {
    if severity.contains(vk::DebugUtilsMessageSeverityFlagsEXT::ERROR) {
        ENGINE_VALIDATION_ERRORS.fetch_add(1, Ordering::SeqCst);
        // SAFETY: the layer passes valid callback data for the duration of the call.
        let message = unsafe { data.as_ref().and_then(|d| d.message_as_c_str()) };
        eprintln!("[engine validation error] {message:?}");
    }
    vk::FALSE
}

#[test]
fn voxelizes_and_renders_on_a_device_it_did_not_create() {
    // SAFETY: every call below follows the Vulkan valid-usage rules for a single-threaded
    // setup; objects are destroyed in reverse order of creation after the device is idle.
    unsafe {
        if std::env::var_os("XDG_RUNTIME_DIR").is_none() {
            std::env::set_var("XDG_RUNTIME_DIR", std::env::temp_dir());
        }
        let entry = ash::Entry::load().expect("Vulkan loader");
        let layers = [c"VK_LAYER_KHRONOS_validation".as_ptr()];
        let extensions = [ash::ext::debug_utils::NAME.as_ptr()];
        let app = vk::ApplicationInfo::default().api_version(vk::API_VERSION_1_3);
        let instance = entry
            .create_instance(
                &vk::InstanceCreateInfo::default()
                    .application_info(&app)
                    .enabled_layer_names(&layers)
                    .enabled_extension_names(&extensions),
                None,
            )
            .expect("instance");
        let debug_utils = ash::ext::debug_utils::Instance::new(&entry, &instance);
        let messenger = debug_utils
            .create_debug_utils_messenger(
                &vk::DebugUtilsMessengerCreateInfoEXT::default()
                    .message_severity(vk::DebugUtilsMessageSeverityFlagsEXT::ERROR)
                    .message_type(vk::DebugUtilsMessageTypeFlagsEXT::VALIDATION)
                    .pfn_user_callback(Some(engine_messenger)),
                None,
            )
            .expect("messenger");
        let physical_device = instance.enumerate_physical_devices().expect("devices")[0];
        let family = instance
            .get_physical_device_queue_family_properties(physical_device)
            .iter()
            .position(|f| f.queue_flags.contains(vk::QueueFlags::GRAPHICS | vk::QueueFlags::COMPUTE))
            .expect("graphics queue") as u32;
        let features = required_device_features();
        let mut features13 =
            vk::PhysicalDeviceVulkan13Features::default().synchronization2(true).dynamic_rendering(true);
        let mut features12 = required_vulkan12_features();
        let extensions: Vec<*const i8> = REQUIRED_DEVICE_EXTENSIONS.iter().map(|n| n.as_ptr()).collect();
        let priorities = [1.0];
        let queues = [vk::DeviceQueueCreateInfo::default().queue_family_index(family).queue_priorities(&priorities)];
        let device = instance
            .create_device(
                physical_device,
                &vk::DeviceCreateInfo::default()
                    .queue_create_infos(&queues)
                    .enabled_features(&features)
                    .enabled_extension_names(&extensions)
                    .push_next(&mut features12)
                    .push_next(&mut features13),
                None,
            )
            .expect("device");
        let queue = device.get_device_queue(family, 0);
        let allocator = Arc::new(Mutex::new(
            Allocator::new(&AllocatorCreateDesc {
                instance: instance.clone(),
                device: device.clone(),
                physical_device,
                debug_settings: Default::default(),
                buffer_device_address: true,
                allocation_sizes: Default::default(),
            })
            .expect("allocator"),
        ));

        let gpu = Arc::new(
            Gpu::from_raw(GpuDesc {
                instance: instance.clone(),
                physical_device,
                device: device.clone(),
                queue,
                queue_family_index: family,
                allocator: allocator.clone(),
                debug_utils: None,
            })
            .expect("wrap the engine's device"),
        );
        let scene = voxgi::scene::cornell::cornell_box();
        let grid = Grid::fit(&scene.bounds(), 32).expect("grid");
        {
            let gpu_scene = GpuScene::upload(&gpu, &scene).expect("upload");
            let voxelizer = Voxelizer::new(&gpu).expect("voxelizer");
            let target = VoxelGrid::new(&gpu, &voxelizer, &gpu_scene, grid, VoxelMode::Conservative, Attributes::ALL)
                .expect("voxel grid");
            let mut profiler = Profiler::new(&gpu).expect("profiler");

            // The engine's own command buffer and submission.
            let pool = device
                .create_command_pool(&vk::CommandPoolCreateInfo::default().queue_family_index(family), None)
                .expect("pool");
            let cmd = device
                .allocate_command_buffers(
                    &vk::CommandBufferAllocateInfo::default().command_pool(pool).command_buffer_count(1),
                )
                .expect("command buffer")[0];
            device.begin_command_buffer(cmd, &vk::CommandBufferBeginInfo::default()).expect("begin");
            profiler.reset(cmd);
            let mut list = PassList::new(&gpu, cmd, &mut profiler);
            voxelizer.record(&mut list, &gpu_scene, &target).expect("record");
            let passes = list.finish();
            assert_eq!(passes.len(), 2, "clear and rasterize: {passes:?}");
            device.end_command_buffer(cmd).expect("end");
            let fence = device.create_fence(&vk::FenceCreateInfo::default(), None).expect("fence");
            let cmds = [cmd];
            device.queue_submit(queue, &[vk::SubmitInfo::default().command_buffers(&cmds)], fence).expect("submit");
            device.wait_for_fences(&[fence], true, u64::MAX).expect("wait");
            device.destroy_fence(fence, None);

            let timings = profiler.read().expect("timings");
            assert!(timings.iter().any(|t| t.name == "voxelize: rasterize" && t.milliseconds > 0.0), "{timings:?}");
            let data = target.read_back().expect("readback");
            let triangles = grid.grid_triangles(&scene);
            let reference = voxgi::reference::voxelize(&triangles, 32, VoxelMode::Conservative);
            let comparison = common::compare(&data, &reference, &triangles, VoxelMode::Conservative);
            assert!(comparison.real_mismatches.is_empty(), "{comparison:?}");
            assert!(comparison.gpu > 0);

            // A GI frame recorded into the same engine command buffer: the static build once,
            // then the frame's passes.
            let builders = VoxelBuilders::new(&gpu).expect("builders");
            let settings = VoxelSettings { resolution: 32, ..Default::default() };
            let voxel_scene = VoxelScene::build(&gpu, &builders, &scene, &settings).expect("voxel scene");
            let mut lighting = SceneLighting::default();
            let renderer = GiRenderer::new(&gpu).expect("renderer");
            let mut frame = FrameTargets::new(&gpu).expect("frame");
            let render = RenderSettings { width: 32, height: 24, shadow_map_size: 64, ..Default::default() };
            let camera = Camera::framing(&scene.bounds(), 45f32.to_radians(), 32.0 / 24.0);
            device.reset_command_pool(pool, vk::CommandPoolResetFlags::empty()).expect("reset pool");
            device.begin_command_buffer(cmd, &vk::CommandBufferBeginInfo::default()).expect("begin");
            profiler.reset(cmd);
            let mut list = PassList::new(&gpu, cmd, &mut profiler);
            renderer
                .record_frame(&mut list, &voxel_scene, &mut lighting, &mut frame, &camera, &render)
                .expect("record frame");
            let passes = list.finish();
            device.end_command_buffer(cmd).expect("end");
            let fence = device.create_fence(&vk::FenceCreateInfo::default(), None).expect("fence");
            device.queue_submit(queue, &[vk::SubmitInfo::default().command_buffers(&cmds)], fence).expect("submit");
            device.wait_for_fences(&[fence], true, u64::MAX).expect("wait");
            device.destroy_fence(fence, None);
            let ran: Vec<&str> = passes.iter().filter(|p| p.skipped.is_none()).map(|p| p.name.as_str()).collect();
            assert!(ran.contains(&"g-buffer") && ran.contains(&"composite"), "{ran:?}");
            let linear = frame.read_linear().expect("linear frame");
            let lit: Vec<&[f32; 4]> = linear.iter().filter(|p| !p[0].is_nan()).collect();
            assert!(lit.len() > linear.len() / 2, "the framed box fills most of the image");
            assert!(lit.iter().all(|p| p[..3].iter().all(|v| v.is_finite() && *v >= 0.0)));
            assert!(lit.iter().any(|p| p[0] > 0.0), "the lamp lights the box");
            device.destroy_command_pool(pool, None);
        }
        // voxgi released everything it created; the engine's objects are still its own.
        assert_eq!(Arc::strong_count(&gpu), 1, "no voxgi object outlives its use");
        drop(gpu);
        drop(Arc::try_unwrap(allocator).expect("voxgi keeps no allocator reference"));
        device.destroy_device(None);
        debug_utils.destroy_debug_utils_messenger(messenger, None);
        instance.destroy_instance(None);
    }
    assert_eq!(ENGINE_VALIDATION_ERRORS.load(Ordering::SeqCst), 0);
}
