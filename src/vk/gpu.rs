//! [`Gpu`]: the device voxgi records with, either the caller's ([`Gpu::from_raw`]: an engine's
//! instance, device, queue and `gpu-allocator`) or a [`super::Context`]'s; with the properties
//! and limits voxgi checks requests against, and what a device must offer
//! ([`missing_requirements`]).

use std::collections::HashMap;
use std::ffi::CStr;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};

use ash::vk;
use gpu_allocator::vulkan::Allocator;

use super::one_shot::OneShot;
use crate::error::{Error, Result};

/// Handles of the caller's Vulkan objects, for [`Gpu::from_raw`].
pub struct GpuDesc {
    /// The instance the device was created from (voxgi queries device properties through it).
    pub instance: ash::Instance,
    /// The physical device of `device`.
    pub physical_device: vk::PhysicalDevice,
    /// The logical device, created with voxgi's requirements enabled (see [`Gpu::from_raw`]).
    pub device: ash::Device,
    /// A queue that supports graphics and compute.
    pub queue: vk::Queue,
    /// The family of `queue`: voxgi's command pools and resources are made for it.
    pub queue_family_index: u32,
    /// The allocator voxgi allocates every buffer and image from, shared with the engine.
    pub allocator: Arc<Mutex<Allocator>>,
    /// `Some` when the instance enabled VK_EXT_debug_utils: passes then carry debug labels.
    pub debug_utils: Option<ash::ext::debug_utils::Device>,
}

/// A snapshot of the allocator's use ([`Gpu::memory_in_use`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MemoryInUse {
    /// Live allocations (buffers and images).
    pub allocations: usize,
    /// Bytes those allocations take.
    pub allocated_bytes: u64,
    /// Bytes of device memory the allocator holds in blocks, used or not.
    pub reserved_bytes: u64,
}

/// The device voxgi records for. It borrows nothing global: every object voxgi creates hangs off
/// this handle, and voxgi never destroys the device, the queue or the allocator it was given.
pub struct Gpu {
    /// As given in [`GpuDesc`].
    pub instance: ash::Instance,
    /// As given in [`GpuDesc`].
    pub physical_device: vk::PhysicalDevice,
    /// As given in [`GpuDesc`].
    pub device: ash::Device,
    /// As given in [`GpuDesc`]; the standalone tools submit to it.
    pub queue: vk::Queue,
    /// As given in [`GpuDesc`].
    pub queue_family_index: u32,
    /// The device's limits and identity, read once; voxgi checks requests against the limits.
    pub properties: vk::PhysicalDeviceProperties,
    /// The device's memory heaps, for the memory budgets of large grids.
    pub memory_properties: vk::PhysicalDeviceMemoryProperties,
    /// The largest buffer voxgi creates: the smaller of maxBufferSize and
    /// maxMemoryAllocationSize (one buffer, one allocation).
    pub max_buffer_bytes: u64,
    pub(crate) timestamp_valid_bits: u32,
    pub(crate) debug_utils: Option<ash::ext::debug_utils::Device>,
    pub(crate) push_descriptor: ash::khr::push_descriptor::Device,
    allocator: Arc<Mutex<Allocator>>,
    /// Idle command buffers of [`Gpu::submit_and_wait`], destroyed with the `Gpu`.
    one_shots: Mutex<Vec<OneShot>>,
    /// Submissions voxgi made and waited for ([`Gpu::submit_and_wait`]).
    waited_submissions: AtomicU64,
    /// The bindings of the descriptor set layouts and the sets of the pipeline layouts voxgi
    /// made, so that each pipeline's shaders are checked against its layout when it is created
    /// (see [`super::reflect`]). A handle the driver reuses after a destruction is registered
    /// anew.
    pub(crate) interfaces: Mutex<LayoutInterfaces>,
}

/// See [`Gpu::interfaces`](Gpu).
#[derive(Default)]
pub(crate) struct LayoutInterfaces {
    pub(crate) sets: HashMap<vk::DescriptorSetLayout, Vec<vk::DescriptorSetLayoutBinding<'static>>>,
    pub(crate) layouts: HashMap<vk::PipelineLayout, Vec<vk::DescriptorSetLayout>>,
}

/// The device features voxgi's passes use. An engine enables these (plus Vulkan 1.3's
/// synchronization2 and dynamicRendering, [`required_vulkan12_features`] and
/// [`REQUIRED_DEVICE_EXTENSIONS`]) when it creates the device it hands to [`Gpu::from_raw`].
pub fn required_device_features() -> vk::PhysicalDeviceFeatures {
    vk::PhysicalDeviceFeatures::default()
        .geometry_shader(true)
        .fragment_stores_and_atomics(true)
        .vertex_pipeline_stores_and_atomics(true)
        .shader_storage_image_extended_formats(true)
        .shader_int64(true)
}

/// Vulkan 1.2's bufferDeviceAddress: the arrays that grow with a scene (the fragment list, the
/// octree's node values and leaf accumulators) are reached by address, so they are not bounded by
/// maxStorageBufferRange (128 MiB on lavapipe), only by the buffer and allocation limits. And
/// 64-bit buffer atomics: the octree's leaf accumulators add two 32-bit sums with one atomic,
/// and light injection adds fixed-point radiance sums.
pub fn required_vulkan12_features() -> vk::PhysicalDeviceVulkan12Features<'static> {
    vk::PhysicalDeviceVulkan12Features::default().buffer_device_address(true).shader_buffer_int64_atomics(true)
}

/// Device extensions voxgi's passes use: push descriptors (passes bind the resources they are
/// given at record time).
pub const REQUIRED_DEVICE_EXTENSIONS: [&CStr; 1] = [ash::khr::push_descriptor::NAME];

/// What of voxgi's requirements `physical_device` lacks (empty when it has them all).
pub fn missing_requirements(instance: &ash::Instance, physical_device: vk::PhysicalDevice) -> Vec<String> {
    // SAFETY: plain queries on a physical device of this instance.
    let (properties, features, extensions) = unsafe {
        (
            instance.get_physical_device_properties(physical_device),
            instance.get_physical_device_features(physical_device),
            instance.enumerate_device_extension_properties(physical_device).unwrap_or_default(),
        )
    };
    let mut missing = Vec::new();
    if properties.api_version < vk::API_VERSION_1_3 {
        missing.push("Vulkan 1.3".to_owned());
    }
    for (supported, feature) in [
        (features.geometry_shader, "geometryShader"),
        (features.fragment_stores_and_atomics, "fragmentStoresAndAtomics"),
        (features.vertex_pipeline_stores_and_atomics, "vertexPipelineStoresAndAtomics"),
        (features.shader_storage_image_extended_formats, "shaderStorageImageExtendedFormats"),
        (features.shader_int64, "shaderInt64"),
    ] {
        if supported == vk::FALSE {
            missing.push(feature.to_owned());
        }
    }
    // The light-view table is one uniform block (gpu_constants::LIGHT_VIEW_TABLE_BYTES).
    let table_bytes = crate::gpu_constants::LIGHT_VIEW_TABLE_BYTES;
    if properties.limits.max_uniform_buffer_range < table_bytes {
        missing.push(format!("maxUniformBufferRange of {table_bytes} bytes (the light-view table)"));
    }
    for name in REQUIRED_DEVICE_EXTENSIONS {
        if !extensions.iter().any(|e| e.extension_name_as_c_str().is_ok_and(|n| n == name)) {
            missing.push(name.to_string_lossy().into_owned());
        }
    }
    if missing.is_empty() {
        let mut vulkan12 = vk::PhysicalDeviceVulkan12Features::default();
        let mut query = vk::PhysicalDeviceFeatures2::default().push_next(&mut vulkan12);
        // SAFETY: the device is Vulkan 1.3, so the 1.2 feature struct may be chained.
        unsafe { instance.get_physical_device_features2(physical_device, &mut query) };
        if vulkan12.buffer_device_address == vk::FALSE {
            missing.push("bufferDeviceAddress".to_owned());
        }
        if vulkan12.shader_buffer_int64_atomics == vk::FALSE {
            missing.push("shaderBufferInt64Atomics".to_owned());
        }
        // The hybrid voxelizer's split compacts its lists with subgroup ballots; light injection
        // reduces the box of the leaves it changed over a subgroup.
        let mut subgroup = vk::PhysicalDeviceSubgroupProperties::default();
        let mut properties2 = vk::PhysicalDeviceProperties2::default().push_next(&mut subgroup);
        // SAFETY: a Vulkan 1.3 device; the subgroup properties are core since 1.1.
        unsafe { instance.get_physical_device_properties2(physical_device, &mut properties2) };
        let ballot =
            vk::SubgroupFeatureFlags::BASIC | vk::SubgroupFeatureFlags::BALLOT | vk::SubgroupFeatureFlags::ARITHMETIC;
        if !subgroup.supported_stages.contains(vk::ShaderStageFlags::COMPUTE)
            || !subgroup.supported_operations.contains(ballot)
        {
            missing.push("subgroup ballot and arithmetic operations in compute shaders".to_owned());
        }
    }
    missing
}

impl Gpu {
    /// Wraps an engine's device.
    ///
    /// # Safety
    /// `device` must have been created from `physical_device` of `instance` with Vulkan 1.3,
    /// [`required_device_features`], synchronization2, dynamicRendering,
    /// [`required_vulkan12_features`] and [`REQUIRED_DEVICE_EXTENSIONS`] enabled; `queue` must
    /// belong to `queue_family_index` of that device; `allocator` must allocate for that device and have been created with
    /// `buffer_device_address: true` (voxgi's large arrays are reached by address).
    /// All of them must outlive the returned `Gpu` and every object created through it.
    pub unsafe fn from_raw(desc: GpuDesc) -> Result<Self> {
        let (mut vulkan11, mut vulkan13) =
            (vk::PhysicalDeviceVulkan11Properties::default(), vk::PhysicalDeviceVulkan13Properties::default());
        let mut properties2 =
            vk::PhysicalDeviceProperties2::default().push_next(&mut vulkan11).push_next(&mut vulkan13);
        // SAFETY: the caller guarantees a Vulkan 1.3 device, whose property structs may be chained.
        unsafe { desc.instance.get_physical_device_properties2(desc.physical_device, &mut properties2) };
        let max_buffer_bytes = vulkan11.max_memory_allocation_size.min(vulkan13.max_buffer_size);
        // SAFETY: the caller guarantees that the handles are valid and belong together.
        let (properties, memory_properties, families) = unsafe {
            (
                desc.instance.get_physical_device_properties(desc.physical_device),
                desc.instance.get_physical_device_memory_properties(desc.physical_device),
                desc.instance.get_physical_device_queue_family_properties(desc.physical_device),
            )
        };
        let family = families.get(desc.queue_family_index as usize).ok_or_else(|| {
            Error::InvalidArgument(format!("queue family {} does not exist", desc.queue_family_index))
        })?;
        if !family.queue_flags.contains(vk::QueueFlags::GRAPHICS | vk::QueueFlags::COMPUTE) {
            return Err(Error::InvalidArgument(format!(
                "queue family {} lacks graphics or compute",
                desc.queue_family_index
            )));
        }
        let push_descriptor = ash::khr::push_descriptor::Device::new(&desc.instance, &desc.device);
        Ok(Self {
            push_descriptor,
            instance: desc.instance,
            physical_device: desc.physical_device,
            device: desc.device,
            queue: desc.queue,
            queue_family_index: desc.queue_family_index,
            properties,
            memory_properties,
            max_buffer_bytes,
            timestamp_valid_bits: family.timestamp_valid_bits,
            debug_utils: desc.debug_utils,
            allocator: desc.allocator,
            one_shots: Mutex::new(Vec::new()),
            waited_submissions: AtomicU64::new(0),
            interfaces: Mutex::new(LayoutInterfaces::default()),
        })
    }

    pub(crate) fn allocator(&self) -> MutexGuard<'_, Allocator> {
        // A poisoned lock only means another thread panicked mid-allocation; the allocator's own
        // state is still consistent enough to free and allocate.
        self.allocator.lock().unwrap_or_else(|poisoned| poisoned.into_inner())
    }

    /// Drops this `Gpu` (and the command buffers it kept), handing back the allocator.
    pub(crate) fn into_allocator(self) -> Arc<Mutex<Allocator>> {
        Arc::clone(&self.allocator)
    }

    /// Refuses a storage buffer of `bytes` that one shader binding could not address, naming it
    /// as `what`.
    pub fn check_storage_range(&self, what: &'static str, bytes: u64) -> Result<()> {
        let range = u64::from(self.properties.limits.max_storage_buffer_range);
        if bytes > range {
            return Err(Error::Limit {
                what,
                requested: bytes,
                limit: range,
                why: "maxStorageBufferRange of the device: one shader binding cannot address more",
            });
        }
        Ok(())
    }

    /// An error naming `what` and `format` unless optimally tiled images of `format` have
    /// `features` on this device (formats beyond those Vulkan requires everywhere).
    pub fn check_format_features(
        &self,
        format: vk::Format,
        features: vk::FormatFeatureFlags,
        what: &str,
    ) -> Result<()> {
        // SAFETY: a plain query on the physical device the instance enumerated.
        let supported = unsafe {
            self.instance.get_physical_device_format_properties(self.physical_device, format).optimal_tiling_features
        };
        if supported.contains(features) {
            return Ok(());
        }
        Err(Error::NoDevice(format!("{what}: the device's {format:?} images lack {:?}", features & !supported)))
    }

    /// Refuses one buffer of `bytes`, named `what`, beyond [`Gpu::max_buffer_bytes`].
    pub fn check_buffer_size(&self, what: &'static str, bytes: u64) -> Result<()> {
        if bytes > self.max_buffer_bytes {
            return Err(Error::Limit {
                what,
                requested: bytes,
                limit: self.max_buffer_bytes,
                why: "maxBufferSize / maxMemoryAllocationSize of the device: one buffer cannot be larger",
            });
        }
        Ok(())
    }

    /// What the allocator holds now (voxgi's allocations and, with a shared allocator, the
    /// engine's): for leak checks and memory reports.
    pub fn memory_in_use(&self) -> MemoryInUse {
        let report = self.allocator().generate_report();
        MemoryInUse {
            allocations: report.allocations.len(),
            allocated_bytes: report.total_allocated_bytes,
            reserved_bytes: report.total_capacity_bytes,
        }
    }

    /// Bytes of the largest device-local heap: the budget for voxel grids.
    pub fn device_local_bytes(&self) -> u64 {
        let heaps = &self.memory_properties.memory_heaps[..self.memory_properties.memory_heap_count as usize];
        heaps
            .iter()
            .filter(|heap| heap.flags.contains(vk::MemoryHeapFlags::DEVICE_LOCAL))
            .map(|heap| heap.size)
            .max()
            .unwrap_or(0)
    }

    /// Whether the device is a CPU rasterizer (lavapipe, SwiftShader): its timestamps do not
    /// bracket compute work, so tools time passes on the host instead.
    pub fn is_software(&self) -> bool {
        self.properties.device_type == vk::PhysicalDeviceType::CPU
    }

    /// The device's name as the driver reports it (it labels every benchmark output).
    pub fn device_name(&self) -> String {
        self.properties
            .device_name_as_c_str()
            .map(|name| name.to_string_lossy().into_owned())
            .unwrap_or_else(|_| "unnamed device".into())
    }

    /// Records with `record` into a command buffer, submits it and waits. For uploads,
    /// readbacks and the standalone tools; an engine records voxgi's passes into its own buffers.
    /// The command buffer is kept and reset for the next call rather than destroyed (see
    /// src/vk/one_shot.rs for why); a call made from inside `record` takes one of its own.
    pub fn submit_and_wait<R>(&self, record: impl FnOnce(vk::CommandBuffer) -> Result<R>) -> Result<R> {
        let device = &self.device;
        let taken = self.one_shots.lock().unwrap_or_else(|poisoned| poisoned.into_inner()).pop();
        let one_shot = match taken {
            Some(one_shot) => one_shot,
            None => OneShot::new(device, self.queue_family_index)?,
        };
        let recorded = one_shot.begin(device).and_then(record).and_then(|value| one_shot.end(device).map(|()| value));
        let value = match recorded {
            Ok(value) => value,
            Err(e) => {
                self.keep_one_shot(one_shot);
                return Err(e);
            }
        };
        // A failed submission or wait may leave the command buffer pending: it is then neither
        // reused nor destroyed (the device is most likely lost).
        self.waited_submissions.fetch_add(1, Ordering::Relaxed);
        one_shot.submit_and_wait(device, self.queue)?;
        self.keep_one_shot(one_shot);
        Ok(value)
    }

    /// How many submissions voxgi has made on this device and waited for (uploads, clears of new
    /// storage, readbacks): a frame that allocates nothing makes none, so frames in flight never
    /// stall on voxgi.
    pub fn waited_submissions(&self) -> u64 {
        self.waited_submissions.load(Ordering::Relaxed)
    }

    fn keep_one_shot(&self, one_shot: OneShot) {
        self.one_shots.lock().unwrap_or_else(|poisoned| poisoned.into_inner()).push(one_shot);
    }

    /// Opens a debug label region when the instance has VK_EXT_debug_utils.
    pub(crate) fn begin_label(&self, cmd: vk::CommandBuffer, name: &std::ffi::CStr) {
        if let Some(debug_utils) = &self.debug_utils {
            let label = vk::DebugUtilsLabelEXT::default().label_name(name);
            // SAFETY: cmd is recording on this device.
            unsafe { debug_utils.cmd_begin_debug_utils_label(cmd, &label) };
        }
    }

    pub(crate) fn end_label(&self, cmd: vk::CommandBuffer) {
        if let Some(debug_utils) = &self.debug_utils {
            // SAFETY: cmd is recording and has an open label region.
            unsafe { debug_utils.cmd_end_debug_utils_label(cmd) };
        }
    }
}

impl Drop for Gpu {
    fn drop(&mut self) {
        let one_shots = std::mem::take(self.one_shots.get_mut().unwrap_or_else(|poisoned| poisoned.into_inner()));
        for one_shot in one_shots {
            one_shot.destroy(&self.device);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vk::{Context, ContextOptions};

    fn idle_one_shots(gpu: &Gpu) -> usize {
        gpu.one_shots.lock().map(|kept| kept.len()).unwrap_or(0)
    }

    #[test]
    fn submissions_reuse_one_command_buffer_and_a_nested_one_gets_its_own() {
        if std::env::var_os("XDG_RUNTIME_DIR").is_none() {
            // SAFETY: set before any thread reads the environment through Vulkan.
            unsafe { std::env::set_var("XDG_RUNTIME_DIR", std::env::temp_dir()) };
        }
        let ctx = Context::new(&ContextOptions::default()).expect("Vulkan with the Khronos validation layer");
        let gpu = ctx.gpu();
        let first = gpu.submit_and_wait(Ok).expect("first submission");
        for _ in 0..3 {
            assert_eq!(gpu.submit_and_wait(Ok).expect("submission"), first, "the command buffer is reused");
            assert_eq!(idle_one_shots(gpu), 1, "one command buffer kept between submissions");
        }
        let (outer, inner) =
            gpu.submit_and_wait(|outer| Ok((outer, gpu.submit_and_wait(Ok)?))).expect("nested submissions");
        assert_ne!(outer, inner, "a submission recorded inside another one has its own command buffer");
        assert_eq!(idle_one_shots(gpu), 2, "both are kept for later submissions");
        let failed = gpu.submit_and_wait(|_| -> Result<()> { Err(Error::InvalidArgument("refused".into())) });
        assert!(failed.is_err(), "a failed recording is reported");
        assert_eq!(gpu.submit_and_wait(|_| Ok(7)).expect("after a failed recording"), 7);
        assert_eq!(idle_one_shots(gpu), 2, "a failed recording gives its command buffer back");
        assert_eq!(ctx.validation().errors(), 0, "the validation layer reported errors");
    }
}
