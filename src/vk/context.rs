//! A standalone Vulkan setup for the tools and tests: an instance with the Khronos validation
//! layer and a counting messenger (every test asserts its error count is 0), a device that
//! prefers a real GPU and falls back to lavapipe, with voxgi's requirements enabled.
//!
//! Synchronization validation is on by default ([`ContextOptions::synchronization_validation`];
//! `tests/sync_validation.rs` shows it catches an undeclared hazard). GPU-assisted validation is
//! off by default: it is slow, and on lavapipe the 1.3.239 layer's instrumented SPIR-V of one
//! renderer shader fails to compile and it reports the octree build's first in-bounds 16-byte
//! store as out of bounds.

use std::ffi::{CStr, c_void};
use std::sync::atomic::{AtomicU32, Ordering};
use std::sync::{Arc, Mutex};

use ash::vk;
use gpu_allocator::vulkan::{Allocator, AllocatorCreateDesc};

use super::gpu::{
    Gpu, GpuDesc, REQUIRED_DEVICE_EXTENSIONS, missing_requirements, required_device_features,
    required_vulkan12_features,
};
use crate::error::{Error, Result, VkResultExt};

const VALIDATION_LAYER: &CStr = c"VK_LAYER_KHRONOS_validation";

/// How the standalone context is set up.
#[derive(Clone, Debug)]
pub struct ContextOptions {
    /// Enable the Khronos validation layer; creation fails if it is not installed.
    pub validation: bool,
    /// With `validation`: also synchronization validation (missing or too weak barriers between
    /// commands are reported as errors).
    pub synchronization_validation: bool,
    /// With `validation`: also GPU-assisted validation (out-of-bounds descriptor accesses
    /// checked by instrumented shaders; slow).
    pub gpu_assisted_validation: bool,
    /// Instance extensions beyond voxgi's own: the surface extensions a window needs.
    pub instance_extensions: Vec<&'static CStr>,
    /// Device extensions beyond [`REQUIRED_DEVICE_EXTENSIONS`]: VK_KHR_swapchain for a window.
    /// A device that lacks one is passed over, with the reason in the error if none is left.
    pub device_extensions: Vec<&'static CStr>,
}

impl Default for ContextOptions {
    fn default() -> Self {
        Self {
            validation: true,
            synchronization_validation: true,
            gpu_assisted_validation: false,
            instance_extensions: Vec::new(),
            device_extensions: Vec::new(),
        }
    }
}

/// Messages the validation layer reported, by severity.
#[derive(Default, Debug)]
pub struct ValidationCounts {
    errors: AtomicU32,
    warnings: AtomicU32,
}

impl ValidationCounts {
    /// Messages of error severity the validation layer reported so far.
    pub fn errors(&self) -> u32 {
        self.errors.load(Ordering::SeqCst)
    }
    /// Messages of warning severity the validation layer reported so far.
    pub fn warnings(&self) -> u32 {
        self.warnings.load(Ordering::SeqCst)
    }
}

struct Messenger {
    loader: ash::ext::debug_utils::Instance,
    handle: vk::DebugUtilsMessengerEXT,
}

/// A Vulkan instance and device of voxgi's own, for the CLI, the tests and the benchmarks.
/// Prefers a real GPU and falls back to a CPU implementation such as lavapipe.
pub struct Context {
    // Dropped by hand in `Drop`, in dependency order.
    gpu: Option<Arc<Gpu>>,
    messenger: Option<Messenger>,
    counts: Arc<ValidationCounts>,
    instance: ash::Instance,
    entry: ash::Entry,
}

unsafe extern "system" fn on_validation_message(
    severity: vk::DebugUtilsMessageSeverityFlagsEXT,
    _types: vk::DebugUtilsMessageTypeFlagsEXT,
    data: *const vk::DebugUtilsMessengerCallbackDataEXT<'_>,
    user_data: *mut c_void,
) -> vk::Bool32 {
    // SAFETY: user_data is the ValidationCounts the Context keeps alive for the messenger's life.
    let counts = unsafe { &*(user_data as *const ValidationCounts) };
    // SAFETY: the layer passes a valid callback data pointer for the duration of the call.
    let message = unsafe { data.as_ref() }
        .and_then(|data| unsafe { data.message_as_c_str() })
        .map(|m| m.to_string_lossy().into_owned())
        .unwrap_or_default();
    if severity.contains(vk::DebugUtilsMessageSeverityFlagsEXT::ERROR) {
        counts.errors.fetch_add(1, Ordering::SeqCst);
        eprintln!("[vulkan validation error] {message}");
    } else if severity.contains(vk::DebugUtilsMessageSeverityFlagsEXT::WARNING) {
        counts.warnings.fetch_add(1, Ordering::SeqCst);
        eprintln!("[vulkan validation warning] {message}");
    }
    vk::FALSE
}

impl Context {
    /// Creates an instance (with the validation layer and a counting messenger when asked),
    /// picks the best device that has what voxgi needs (a discrete GPU first, a CPU driver such
    /// as lavapipe last) and creates it with a graphics + compute queue and an allocator.
    pub fn new(options: &ContextOptions) -> Result<Self> {
        // SAFETY: loading the system Vulkan loader has no preconditions beyond its presence.
        let entry = unsafe { ash::Entry::load() }.map_err(|e| Error::Loader(e.to_string()))?;
        // SAFETY: plain query on a loaded entry.
        let layers = unsafe { entry.enumerate_instance_layer_properties() }.vk("vkEnumerateInstanceLayerProperties")?;
        let has_validation =
            layers.iter().any(|layer| layer.layer_name_as_c_str().is_ok_and(|name| name == VALIDATION_LAYER));
        if options.validation && !has_validation {
            return Err(Error::NoDevice(
                "the Khronos validation layer is not installed (Debian: vulkan-validationlayers)".into(),
            ));
        }
        // SAFETY: plain query on a loaded entry.
        let extensions = unsafe { entry.enumerate_instance_extension_properties(None) }
            .vk("vkEnumerateInstanceExtensionProperties")?;
        let has_debug_utils = extensions
            .iter()
            .any(|ext| ext.extension_name_as_c_str().is_ok_and(|name| name == ash::ext::debug_utils::NAME));

        let app = vk::ApplicationInfo::default()
            .application_name(c"voxgi")
            .engine_name(c"voxgi")
            .api_version(vk::API_VERSION_1_3);
        let layer_names: Vec<*const i8> = if options.validation { vec![VALIDATION_LAYER.as_ptr()] } else { vec![] };
        for &wanted in &options.instance_extensions {
            if !extensions.iter().any(|ext| ext.extension_name_as_c_str().is_ok_and(|name| name == wanted)) {
                return Err(Error::NoDevice(format!(
                    "the Vulkan instance lacks the extension {}",
                    wanted.to_string_lossy()
                )));
            }
        }
        // VK_EXT_validation_features is the layer's own extension.
        // SAFETY: plain query on a loaded entry, for a layer that is installed.
        let layer_extensions = if options.validation {
            unsafe { entry.enumerate_instance_extension_properties(Some(VALIDATION_LAYER)) }
                .vk("vkEnumerateInstanceExtensionProperties")?
        } else {
            Vec::new()
        };
        let has_validation_features = layer_extensions
            .iter()
            .any(|ext| ext.extension_name_as_c_str().is_ok_and(|name| name == ash::ext::validation_features::NAME));
        let mut enables = Vec::new();
        if options.validation && options.synchronization_validation {
            enables.push(vk::ValidationFeatureEnableEXT::SYNCHRONIZATION_VALIDATION);
        }
        if options.validation && options.gpu_assisted_validation {
            enables.push(vk::ValidationFeatureEnableEXT::GPU_ASSISTED);
        }
        if !enables.is_empty() && !has_validation_features {
            return Err(Error::NoDevice(
                "the validation layer lacks VK_EXT_validation_features (synchronization / GPU-assisted validation)"
                    .into(),
            ));
        }
        let extension_names: Vec<*const i8> = has_debug_utils
            .then_some(ash::ext::debug_utils::NAME)
            .into_iter()
            .chain((!enables.is_empty()).then_some(ash::ext::validation_features::NAME))
            .chain(options.instance_extensions.iter().copied())
            .map(CStr::as_ptr)
            .collect();
        let counts = Arc::new(ValidationCounts::default());
        let mut messenger_info = vk::DebugUtilsMessengerCreateInfoEXT::default()
            .message_severity(
                vk::DebugUtilsMessageSeverityFlagsEXT::ERROR | vk::DebugUtilsMessageSeverityFlagsEXT::WARNING,
            )
            .message_type(
                vk::DebugUtilsMessageTypeFlagsEXT::GENERAL
                    | vk::DebugUtilsMessageTypeFlagsEXT::VALIDATION
                    | vk::DebugUtilsMessageTypeFlagsEXT::PERFORMANCE,
            )
            .pfn_user_callback(Some(on_validation_message))
            .user_data(Arc::as_ptr(&counts) as *mut c_void);
        let mut instance_info = vk::InstanceCreateInfo::default()
            .application_info(&app)
            .enabled_layer_names(&layer_names)
            .enabled_extension_names(&extension_names);
        if has_debug_utils && options.validation {
            // Also catches messages from instance creation itself.
            instance_info = instance_info.push_next(&mut messenger_info);
        }
        let mut validation_features = vk::ValidationFeaturesEXT::default().enabled_validation_features(&enables);
        if !enables.is_empty() {
            instance_info = instance_info.push_next(&mut validation_features);
        }
        // SAFETY: every pointer in instance_info lives until the call returns.
        let instance = unsafe { entry.create_instance(&instance_info, None) }.vk("vkCreateInstance")?;

        let mut context = Self { gpu: None, messenger: None, counts, instance, entry };
        if has_debug_utils && options.validation {
            let loader = ash::ext::debug_utils::Instance::new(&context.entry, &context.instance);
            // SAFETY: the instance enabled VK_EXT_debug_utils; the counts outlive the messenger.
            let handle = unsafe { loader.create_debug_utils_messenger(&messenger_info, None) }
                .vk("vkCreateDebugUtilsMessengerEXT")?;
            context.messenger = Some(Messenger { loader, handle });
        }
        context.gpu = Some(Arc::new(context.create_gpu(has_debug_utils, &options.device_extensions)?));
        Ok(context)
    }

    fn create_gpu(&self, has_debug_utils: bool, extra_extensions: &[&'static CStr]) -> Result<Gpu> {
        let instance = &self.instance;
        let (physical_device, queue_family_index) = pick_physical_device(instance, extra_extensions)?;
        let priorities = [1.0];
        let queue_info =
            [vk::DeviceQueueCreateInfo::default().queue_family_index(queue_family_index).queue_priorities(&priorities)];
        let features = required_device_features();
        let mut features13 =
            vk::PhysicalDeviceVulkan13Features::default().synchronization2(true).dynamic_rendering(true);
        let mut features12 = required_vulkan12_features();
        let extensions: Vec<*const i8> =
            REQUIRED_DEVICE_EXTENSIONS.iter().chain(extra_extensions).map(|name| name.as_ptr()).collect();
        let device_info = vk::DeviceCreateInfo::default()
            .queue_create_infos(&queue_info)
            .enabled_features(&features)
            .enabled_extension_names(&extensions)
            .push_next(&mut features12)
            .push_next(&mut features13);
        // SAFETY: the physical device was enumerated from this instance and supports the features.
        let device = unsafe { instance.create_device(physical_device, &device_info, None) }.vk("vkCreateDevice")?;
        // SAFETY: the family was requested with one queue.
        let queue = unsafe { device.get_device_queue(queue_family_index, 0) };
        let allocator = Allocator::new(&AllocatorCreateDesc {
            instance: instance.clone(),
            device: device.clone(),
            physical_device,
            debug_settings: Default::default(),
            buffer_device_address: true,
            allocation_sizes: Default::default(),
        })
        .map_err(|source| Error::Allocation { what: "the allocator".into(), source })?;
        let debug_utils = has_debug_utils.then(|| ash::ext::debug_utils::Device::new(instance, &device));
        // SAFETY: the handles were created together just above, with the features voxgi needs.
        unsafe {
            Gpu::from_raw(GpuDesc {
                instance: instance.clone(),
                physical_device,
                device,
                queue,
                queue_family_index,
                allocator: Arc::new(Mutex::new(allocator)),
                debug_utils,
            })
        }
    }

    /// The device every voxgi object is created on.
    pub fn gpu(&self) -> &Arc<Gpu> {
        self.gpu.as_ref().expect("set in Context::new")
    }

    /// The loaded Vulkan entry points (a window creates its surface through them).
    pub fn entry(&self) -> &ash::Entry {
        &self.entry
    }

    /// The instance the device was created from.
    pub fn instance(&self) -> &ash::Instance {
        &self.instance
    }

    /// What the validation layer has reported (all zero without validation).
    pub fn validation(&self) -> &ValidationCounts {
        &self.counts
    }
}

fn pick_physical_device(instance: &ash::Instance, extra_extensions: &[&CStr]) -> Result<(vk::PhysicalDevice, u32)> {
    // SAFETY: plain queries on a valid instance.
    let devices = unsafe { instance.enumerate_physical_devices() }.vk("vkEnumeratePhysicalDevices")?;
    let mut rejected = Vec::new();
    let mut best: Option<(u32, vk::PhysicalDevice, u32)> = None;
    for physical_device in devices {
        // SAFETY: physical_device comes from this instance.
        let (properties, families) = unsafe {
            (
                instance.get_physical_device_properties(physical_device),
                instance.get_physical_device_queue_family_properties(physical_device),
            )
        };
        let name = properties.device_name_as_c_str().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
        let mut missing = missing_requirements(instance, physical_device);
        // SAFETY: plain query on a physical device of this instance.
        let available = unsafe { instance.enumerate_device_extension_properties(physical_device) }.unwrap_or_default();
        for &wanted in extra_extensions {
            if !available.iter().any(|e| e.extension_name_as_c_str().is_ok_and(|name| name == wanted)) {
                missing.push(wanted.to_string_lossy().into_owned());
            }
        }
        if !missing.is_empty() {
            rejected.push(format!("{name}: lacks {missing:?}"));
            continue;
        }
        let Some(family) =
            families.iter().position(|f| f.queue_flags.contains(vk::QueueFlags::GRAPHICS | vk::QueueFlags::COMPUTE))
        else {
            rejected.push(format!("{name}: no graphics+compute queue"));
            continue;
        };
        let score = match properties.device_type {
            vk::PhysicalDeviceType::DISCRETE_GPU => 4,
            vk::PhysicalDeviceType::INTEGRATED_GPU => 3,
            vk::PhysicalDeviceType::VIRTUAL_GPU => 2,
            _ => 1,
        };
        if best.is_none_or(|(best_score, _, _)| score > best_score) {
            best = Some((score, physical_device, family as u32));
        }
    }
    best.map(|(_, device, family)| (device, family))
        .ok_or_else(|| Error::NoDevice(format!("no suitable device; rejected: {rejected:?}")))
}

impl Drop for Context {
    fn drop(&mut self) {
        if let Some(gpu) = self.gpu.take() {
            // SAFETY: waiting for idle has no preconditions on a valid device.
            let _ = unsafe { gpu.device.device_wait_idle() };
            match Arc::try_unwrap(gpu) {
                Ok(gpu) => {
                    let device = gpu.device.clone();
                    // The allocator frees its memory blocks, so it goes before the device.
                    drop(gpu.into_allocator());
                    // SAFETY: every object voxgi created through this device held an Arc<Gpu>,
                    // and none is left, so nothing uses the device any more.
                    unsafe { device.destroy_device(None) };
                }
                Err(_) => eprintln!("voxgi: GPU objects outlived their Context; the device is leaked"),
            }
        }
        if let Some(messenger) = self.messenger.take() {
            // SAFETY: the messenger belongs to this instance and is destroyed once.
            unsafe { messenger.loader.destroy_debug_utils_messenger(messenger.handle, None) };
        }
        // SAFETY: every child object of the instance is gone.
        unsafe { self.instance.destroy_instance(None) };
    }
}
