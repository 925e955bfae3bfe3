//! Buffers, images and texel views on the `gpu-allocator` heap. Arrays that grow with a scene
//! are one buffer each, reached by buffer device address ([`Buffer::device_array`]), so they are
//! bounded by [`super::Gpu::max_buffer_bytes`] rather than by `maxStorageBufferRange`; what a pass
//! only reads it may load through a [`TexelView`], bounded by `maxTexelBufferElements`. Both
//! limits are checked when an array is made, and a request beyond them is refused by name.

use std::sync::{Arc, Mutex};

use ash::vk;
use gpu_allocator::MemoryLocation;
use gpu_allocator::vulkan::{Allocation, AllocationCreateDesc, AllocationScheme};

use super::gpu::Gpu;
use crate::error::{Error, Result, VkResultExt};

/// The smallest buffer created: zero-sized buffers are invalid in Vulkan, so an empty array
/// still gets a handle, large enough for one element of the widest texel view (RGBA32).
const MIN_BUFFER_BYTES: u64 = 16;

/// A buffer and its memory; released when dropped. The GPU must be done with it by then.
pub struct Buffer {
    gpu: Arc<Gpu>,
    /// The Vulkan handle.
    pub raw: vk::Buffer,
    /// Bytes.
    pub size: u64,
    /// Where shaders reach it through GL_EXT_buffer_reference (created with
    /// SHADER_DEVICE_ADDRESS usage), else `None`.
    address: Option<vk::DeviceAddress>,
    allocation: Option<Allocation>,
}

impl Buffer {
    /// Creates a buffer of `size` bytes in `location` memory, named `name` for debuggers.
    pub fn new(
        gpu: &Arc<Gpu>,
        name: &str,
        size: u64,
        usage: vk::BufferUsageFlags,
        location: MemoryLocation,
    ) -> Result<Self> {
        let device = &gpu.device;
        let info = vk::BufferCreateInfo::default()
            .size(size.max(MIN_BUFFER_BYTES))
            .usage(usage)
            .sharing_mode(vk::SharingMode::EXCLUSIVE);
        // SAFETY: valid device and create info.
        let raw = unsafe { device.create_buffer(&info, None) }.vk("vkCreateBuffer")?;
        // SAFETY: raw was just created on this device.
        let requirements = unsafe { device.get_buffer_memory_requirements(raw) };
        let allocation = gpu.allocator().allocate(&AllocationCreateDesc {
            name,
            requirements,
            location,
            linear: true,
            allocation_scheme: AllocationScheme::GpuAllocatorManaged,
        });
        let allocation = match allocation {
            Ok(allocation) => allocation,
            Err(source) => {
                // SAFETY: the buffer has no memory bound and is not in use.
                unsafe { device.destroy_buffer(raw, None) };
                return Err(Error::Allocation { what: format!("buffer '{name}' ({size} bytes)"), source });
            }
        };
        let mut buffer = Self { gpu: gpu.clone(), raw, size, address: None, allocation: Some(allocation) };
        // SAFETY: the allocation satisfies the buffer's requirements and is not bound elsewhere.
        unsafe {
            let allocation = buffer.allocation.as_ref().expect("set above");
            device.bind_buffer_memory(raw, allocation.memory(), allocation.offset())
        }
        .vk("vkBindBufferMemory")?;
        if usage.contains(vk::BufferUsageFlags::SHADER_DEVICE_ADDRESS) {
            // SAFETY: the buffer has SHADER_DEVICE_ADDRESS usage and its memory is bound; the
            // device enabled bufferDeviceAddress (a voxgi requirement).
            buffer.address =
                Some(unsafe { device.get_buffer_device_address(&vk::BufferDeviceAddressInfo::default().buffer(raw)) });
        }
        Ok(buffer)
    }

    /// A device-local storage buffer that shaders reach by address (see
    /// glsl/device_arrays.glsl), refused beyond [`Gpu::max_buffer_bytes`] before anything is
    /// allocated; unlike a descriptor, an address is not bounded by maxStorageBufferRange.
    pub fn device_array(gpu: &Arc<Gpu>, name: &'static str, bytes: u64) -> Result<Self> {
        gpu.check_buffer_size(name, bytes)?;
        let usage = vk::BufferUsageFlags::STORAGE_BUFFER
            | vk::BufferUsageFlags::SHADER_DEVICE_ADDRESS
            | vk::BufferUsageFlags::STORAGE_TEXEL_BUFFER
            | vk::BufferUsageFlags::TRANSFER_SRC
            | vk::BufferUsageFlags::TRANSFER_DST;
        Self::new(gpu, name, bytes, usage, MemoryLocation::GpuOnly)
    }

    /// The address shaders reach the buffer at; an error for a buffer created without
    /// SHADER_DEVICE_ADDRESS usage.
    pub fn device_address(&self) -> Result<vk::DeviceAddress> {
        self.address
            .ok_or_else(|| Error::InvalidArgument("the buffer was created without SHADER_DEVICE_ADDRESS usage".into()))
    }

    /// A host-visible buffer holding `data`.
    pub fn with_data<T: bytemuck::Pod>(
        gpu: &Arc<Gpu>,
        name: &str,
        data: &[T],
        usage: vk::BufferUsageFlags,
    ) -> Result<Self> {
        let bytes: &[u8] = bytemuck::cast_slice(data);
        let mut buffer = Self::new(gpu, name, bytes.len() as u64, usage, MemoryLocation::CpuToGpu)?;
        buffer.mapped_mut()?[..bytes.len()].copy_from_slice(bytes);
        Ok(buffer)
    }

    /// Copies a (device-local) buffer back through a staging buffer and waits. For tests, tools
    /// and the occasional readback; the buffer must be a TRANSFER_SRC and idle.
    pub fn download<T: bytemuck::Pod>(&self) -> Result<Vec<T>> {
        let staging = Buffer::new(
            &self.gpu,
            "download staging",
            self.size,
            vk::BufferUsageFlags::TRANSFER_DST,
            MemoryLocation::GpuToCpu,
        )?;
        self.gpu.submit_and_wait(|cmd| {
            let region = [vk::BufferCopy::default().size(self.size.max(4))];
            // SAFETY: both buffers hold at least region.size bytes; the caller keeps self idle.
            unsafe { self.gpu.device.cmd_copy_buffer(cmd, self.raw, staging.raw, &region) };
            transfers_visible_to_host(&self.gpu.device, cmd);
            Ok(())
        })?;
        staging.read()
    }

    /// Overwrites the start of a host-visible buffer with `data`. The GPU must not be using it.
    pub fn write<T: bytemuck::Pod>(&mut self, data: &[T]) -> Result<()> {
        let bytes: &[u8] = bytemuck::cast_slice(data);
        let mapped = self.mapped_mut()?;
        if bytes.len() > mapped.len() {
            return Err(Error::InvalidArgument(format!(
                "{} bytes do not fit a {}-byte buffer",
                bytes.len(),
                mapped.len()
            )));
        }
        mapped[..bytes.len()].copy_from_slice(bytes);
        Ok(())
    }

    fn mapped_mut(&mut self) -> Result<&mut [u8]> {
        self.allocation
            .as_mut()
            .and_then(|a| a.mapped_slice_mut())
            .ok_or_else(|| Error::InvalidArgument("buffer is not host-visible".into()))
    }

    /// The buffer's contents, for host-visible buffers (after the GPU finished writing them).
    pub fn read<T: bytemuck::Pod>(&self) -> Result<Vec<T>> {
        let bytes = self
            .allocation
            .as_ref()
            .and_then(|a| a.mapped_slice())
            .ok_or_else(|| Error::InvalidArgument("buffer is not host-visible".into()))?;
        let len = (self.size as usize / size_of::<T>()) * size_of::<T>();
        Ok(bytemuck::pod_collect_to_vec(&bytes[..len]))
    }
}

/// A storage texel buffer view of a whole [`Buffer`]: read-only passes load an array through
/// it with `imageLoad`, which llvmpipe does without the loop over the lanes that a storage or
/// addressed load costs it (see glsl/device_arrays.glsl and [`crate::passes::octree`]).
pub struct TexelView {
    gpu: Arc<Gpu>,
    /// The Vulkan handle.
    pub raw: vk::BufferView,
}

impl TexelView {
    /// A view of `buffer` as elements of `format`, `element_bytes` each; refused beyond the
    /// device's maxTexelBufferElements, naming the array `what`.
    pub fn new(buffer: &Buffer, what: &'static str, format: vk::Format, element_bytes: u64) -> Result<Self> {
        let gpu = &buffer.gpu;
        let elements = buffer.size / element_bytes;
        let limit = u64::from(gpu.properties.limits.max_texel_buffer_elements);
        if elements > limit {
            return Err(Error::Limit {
                what,
                requested: elements,
                limit,
                why: "maxTexelBufferElements of the device: a read-only pass views the array as a texel buffer",
            });
        }
        let info = vk::BufferViewCreateInfo::default()
            .buffer(buffer.raw)
            .format(format)
            .offset(0)
            .range(elements.max(1) * element_bytes);
        // SAFETY: the buffer is alive, was created with STORAGE_TEXEL_BUFFER usage (every
        // device array is) and holds at least `range` bytes.
        let raw = unsafe { gpu.device.create_buffer_view(&info, None) }.vk("vkCreateBufferView")?;
        Ok(Self { gpu: gpu.clone(), raw })
    }
}

impl Drop for TexelView {
    fn drop(&mut self) {
        // SAFETY: the owner guarantees no pending submission reads through the view.
        unsafe { self.gpu.device.destroy_buffer_view(self.raw, None) };
    }
}

impl Drop for Buffer {
    fn drop(&mut self) {
        // SAFETY: the owner guarantees the GPU no longer uses the buffer.
        unsafe { self.gpu.device.destroy_buffer(self.raw, None) };
        if let Some(allocation) = self.allocation.take() {
            let _ = self.gpu.allocator().free(allocation);
        }
    }
}

/// What to create: a 2D, 2D-array or 3D image with its mip levels.
#[derive(Clone, Copy, Debug)]
pub struct ImageDesc {
    /// 2D or 3D.
    pub image_type: vk::ImageType,
    /// Texels of the top level.
    pub extent: vk::Extent3D,
    /// The texel format.
    pub format: vk::Format,
    /// Levels, the top one included.
    pub mip_levels: u32,
    /// Layers of a 2D image.
    pub array_layers: u32,
    /// View the image as a 2D array (whatever its layer count), with a 2D view per layer.
    pub array: bool,
    /// How the image will be used.
    pub usage: vk::ImageUsageFlags,
}

impl ImageDesc {
    /// A single-level 2D image.
    pub fn image_2d(width: u32, height: u32, format: vk::Format, usage: vk::ImageUsageFlags) -> Self {
        Self {
            image_type: vk::ImageType::TYPE_2D,
            extent: vk::Extent3D { width, height, depth: 1 },
            format,
            mip_levels: 1,
            array_layers: 1,
            array: false,
            usage,
        }
    }
}

/// An image with one view over all its mip levels and layers (and, for arrays, one view per
/// layer); released when dropped. It remembers the layout the commands recorded so far leave it
/// in, so that a [`crate::vk::pass_list::PassList`] can transition it.
pub struct Image {
    gpu: Arc<Gpu>,
    /// The Vulkan handle.
    pub raw: vk::Image,
    /// A view of every level and layer.
    pub view: vk::ImageView,
    /// One 2D view per layer of an array image (empty otherwise), for rendering into a layer.
    pub layer_views: Vec<vk::ImageView>,
    /// Texels of the top level.
    pub extent: vk::Extent3D,
    /// The texel format.
    pub format: vk::Format,
    /// Levels, the top one included.
    pub mip_levels: u32,
    /// Layers (1 but for arrays).
    pub array_layers: u32,
    /// How it may be used.
    pub usage: vk::ImageUsageFlags,
    layout: Mutex<vk::ImageLayout>,
    /// `None` for the engine's image, wrapped by [`Image::from_raw`]: voxgi never destroys it.
    allocation: Option<Allocation>,
}

impl Image {
    /// Wraps an image the engine owns, so that voxgi's passes can read or write it (an engine's
    /// G-buffer or output target). voxgi tracks its layout from `layout` on and never destroys
    /// the image or its view.
    ///
    /// # Safety
    /// `raw` must be an image of `gpu`'s device created with `desc`'s type, extent, format,
    /// levels, layers and usage; `view` a view of `raw` over every level and layer of that type;
    /// `layout` the layout the image will be in when the first voxgi command recorded with the
    /// wrapper executes (tell voxgi of later changes the engine makes with
    /// [`Image::assume_layout`]). Both handles must outlive the wrapper and every submission
    /// that uses it.
    pub unsafe fn from_raw(
        gpu: &Arc<Gpu>,
        raw: vk::Image,
        view: vk::ImageView,
        desc: &ImageDesc,
        layout: vk::ImageLayout,
    ) -> Self {
        Self::assemble(gpu, (raw, view), desc, layout, None)
    }

    /// The image `raw` (with `view`) made as `desc` describes: voxgi's own when it comes with
    /// its `allocation`, the engine's (never destroyed) without.
    fn assemble(
        gpu: &Arc<Gpu>,
        (raw, view): (vk::Image, vk::ImageView),
        desc: &ImageDesc,
        layout: vk::ImageLayout,
        allocation: Option<Allocation>,
    ) -> Self {
        Self {
            gpu: gpu.clone(),
            raw,
            view,
            layer_views: Vec::new(),
            extent: desc.extent,
            format: desc.format,
            mip_levels: desc.mip_levels,
            array_layers: desc.array_layers,
            usage: desc.usage,
            layout: Mutex::new(layout),
            allocation,
        }
    }

    /// Tells voxgi that the engine's own commands, recorded since voxgi's last use of the image,
    /// leave it in `layout` (for an image wrapped by [`Image::from_raw`] that the engine
    /// renders into between frames).
    pub fn assume_layout(&self, layout: vk::ImageLayout) {
        self.set_layout(layout);
    }

    /// Creates a single-layer image (see [`Image::with_desc`]).
    pub fn new(
        gpu: &Arc<Gpu>,
        name: &str,
        image_type: vk::ImageType,
        extent: vk::Extent3D,
        format: vk::Format,
        mip_levels: u32,
        usage: vk::ImageUsageFlags,
    ) -> Result<Self> {
        Self::with_desc(
            gpu,
            name,
            &ImageDesc { image_type, extent, format, mip_levels, array_layers: 1, array: false, usage },
        )
    }

    /// A zeroed 3D image that compute passes fill in parts and samplers read (brick pools,
    /// lattice atlases: a filtered fetch at a filled region's edge must read defined texels).
    /// An extent beyond the device's maxImageDimension3D is refused as the limit on `what`,
    /// with `layout` saying why the image is that large.
    pub fn zeroed_volume(
        gpu: &Arc<Gpu>,
        name: &str,
        extent: vk::Extent3D,
        format: vk::Format,
        what: &'static str,
        layout: &'static str,
    ) -> Result<Self> {
        let limit = gpu.properties.limits.max_image_dimension3_d;
        let largest = extent.width.max(extent.height).max(extent.depth);
        if largest > limit {
            return Err(Error::Limit { what, requested: u64::from(largest), limit: u64::from(limit), why: layout });
        }
        let usage = vk::ImageUsageFlags::STORAGE
            | vk::ImageUsageFlags::SAMPLED
            | vk::ImageUsageFlags::TRANSFER_SRC
            | vk::ImageUsageFlags::TRANSFER_DST;
        let image = Self::new(gpu, name, vk::ImageType::TYPE_3D, extent, format, 1, usage)?;
        image.clear_to_zero()?;
        Ok(image)
    }

    /// Creates the image `desc` describes, with its views, in device-local memory, named `name`
    /// for debuggers; it starts in `UNDEFINED` layout.
    pub fn with_desc(gpu: &Arc<Gpu>, name: &str, desc: &ImageDesc) -> Result<Self> {
        let device = &gpu.device;
        let info = vk::ImageCreateInfo::default()
            .image_type(desc.image_type)
            .format(desc.format)
            .extent(desc.extent)
            .mip_levels(desc.mip_levels)
            .array_layers(desc.array_layers)
            .samples(vk::SampleCountFlags::TYPE_1)
            .tiling(vk::ImageTiling::OPTIMAL)
            .usage(desc.usage)
            .sharing_mode(vk::SharingMode::EXCLUSIVE)
            .initial_layout(vk::ImageLayout::UNDEFINED);
        // SAFETY: valid device and create info.
        let raw = unsafe { device.create_image(&info, None) }.vk("vkCreateImage")?;
        // SAFETY: raw was just created on this device.
        let requirements = unsafe { device.get_image_memory_requirements(raw) };
        let allocation = match gpu.allocator().allocate(&AllocationCreateDesc {
            name,
            requirements,
            location: MemoryLocation::GpuOnly,
            linear: false,
            allocation_scheme: AllocationScheme::GpuAllocatorManaged,
        }) {
            Ok(allocation) => allocation,
            Err(source) => {
                // SAFETY: the image has no memory bound and is not in use.
                unsafe { device.destroy_image(raw, None) };
                return Err(Error::Allocation {
                    what: format!("image '{name}' ({} bytes)", requirements.size),
                    source,
                });
            }
        };
        // SAFETY: the allocation satisfies the image's requirements.
        let bound = unsafe { device.bind_image_memory(raw, allocation.memory(), allocation.offset()) };
        let mut image =
            Self::assemble(gpu, (raw, vk::ImageView::null()), desc, vk::ImageLayout::UNDEFINED, Some(allocation));
        bound.vk("vkBindImageMemory")?;
        let whole_type = match (desc.image_type, desc.array || desc.array_layers > 1) {
            (vk::ImageType::TYPE_3D, _) => vk::ImageViewType::TYPE_3D,
            (_, false) => vk::ImageViewType::TYPE_2D,
            (_, true) => vk::ImageViewType::TYPE_2D_ARRAY,
        };
        image.view = image.create_view(whole_type, image.subresource_range())?;
        if whole_type == vk::ImageViewType::TYPE_2D_ARRAY {
            for layer in 0..desc.array_layers {
                let range = image.subresource_range().base_array_layer(layer).layer_count(1);
                let view = image.create_view(vk::ImageViewType::TYPE_2D, range)?;
                image.layer_views.push(view);
            }
        }
        Ok(image)
    }

    fn create_view(&self, view_type: vk::ImageViewType, range: vk::ImageSubresourceRange) -> Result<vk::ImageView> {
        let info = vk::ImageViewCreateInfo::default()
            .image(self.raw)
            .view_type(view_type)
            .format(self.format)
            .subresource_range(range);
        // SAFETY: the image is bound to memory; the view covers existing subresources.
        unsafe { self.gpu.device.create_image_view(&info, None) }.vk("vkCreateImageView")
    }

    /// GPU memory the image's allocation holds.
    pub fn bytes(&self) -> u64 {
        self.allocation.as_ref().map_or(0, |a| a.size())
    }

    /// The aspect of a depth format, else colour.
    pub fn aspect(&self) -> vk::ImageAspectFlags {
        aspect_of(self.format)
    }

    /// Every mip level and layer.
    pub fn subresource_range(&self) -> vk::ImageSubresourceRange {
        vk::ImageSubresourceRange::default()
            .aspect_mask(self.aspect())
            .base_mip_level(0)
            .level_count(self.mip_levels)
            .base_array_layer(0)
            .layer_count(self.array_layers)
    }

    /// The layout the commands recorded so far leave the image in, as far as voxgi tracks it.
    pub fn layout(&self) -> vk::ImageLayout {
        *self.layout.lock().unwrap_or_else(|poisoned| poisoned.into_inner())
    }

    /// Records that the commands recorded so far leave the image in `layout`.
    pub(crate) fn set_layout(&self, layout: vk::ImageLayout) {
        *self.layout.lock().unwrap_or_else(|poisoned| poisoned.into_inner()) = layout;
    }

    /// Fills every texel with zero and waits; for images created once whose passes write only
    /// parts of them (brick pools, lattice atlases), so that a filtered fetch at a written
    /// region's edge never reads undefined memory. Leaves the image in GENERAL.
    pub fn clear_to_zero(&self) -> Result<()> {
        let device = &self.gpu.device;
        let range = self.subresource_range();
        let write = (vk::PipelineStageFlags2::CLEAR, vk::AccessFlags2::TRANSFER_WRITE);
        self.gpu.submit_and_wait(|cmd| {
            let layouts = (vk::ImageLayout::UNDEFINED, vk::ImageLayout::GENERAL);
            super::barrier::image_range_layout(
                device,
                cmd,
                self.raw,
                range,
                layouts,
                (vk::PipelineStageFlags2::NONE, vk::AccessFlags2::NONE),
                write,
            );
            // SAFETY: the image is in GENERAL layout and was created with TRANSFER_DST usage.
            unsafe {
                device.cmd_clear_color_image(
                    cmd,
                    self.raw,
                    vk::ImageLayout::GENERAL,
                    &vk::ClearColorValue { float32: [0.0; 4] },
                    &[range],
                )
            };
            let visible =
                (vk::PipelineStageFlags2::ALL_COMMANDS, vk::AccessFlags2::MEMORY_READ | vk::AccessFlags2::MEMORY_WRITE);
            super::barrier::image_range_layout(
                device,
                cmd,
                self.raw,
                range,
                (vk::ImageLayout::GENERAL, vk::ImageLayout::GENERAL),
                write,
                visible,
            );
            Ok(())
        })?;
        self.set_layout(vk::ImageLayout::GENERAL);
        Ok(())
    }

    /// Copies mip level 0 (every layer) back to the host, texels x fastest, then layers, and
    /// waits; the image returns to the layout it was in (GENERAL if never used). `T` is one
    /// texel (e.g. `u32` for R32_UINT, `[f32; 4]` for R32G32B32A32_SFLOAT). For tests, tools
    /// and readbacks, not for frames.
    pub fn download<T: bytemuck::Pod>(&self) -> Result<Vec<T>> {
        let bytes = self.level0_texels() * size_of::<T>() as u64;
        let staging = Buffer::new(
            &self.gpu,
            "image readback",
            bytes,
            vk::BufferUsageFlags::TRANSFER_DST,
            MemoryLocation::GpuToCpu,
        )?;
        let read = (vk::PipelineStageFlags2::ALL_TRANSFER, vk::AccessFlags2::TRANSFER_READ);
        self.transfer_level0(vk::ImageLayout::TRANSFER_SRC_OPTIMAL, read, |cmd, region| {
            // SAFETY: the image is in TRANSFER_SRC_OPTIMAL; the buffer holds every layer of level 0.
            unsafe {
                self.gpu.device.cmd_copy_image_to_buffer(
                    cmd,
                    self.raw,
                    vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                    staging.raw,
                    region,
                )
            };
            transfers_visible_to_host(&self.gpu.device, cmd);
        })?;
        staging.read()
    }

    /// Overwrites mip level 0 (every layer) with `texels`, laid out as [`Image::download`]
    /// returns them, and waits; the image returns to the layout it was in. The image must have
    /// TRANSFER_DST usage and be idle. For tools and studies, not for frames.
    pub fn upload<T: bytemuck::Pod>(&self, texels: &[T]) -> Result<()> {
        let expected = self.level0_texels();
        if texels.len() as u64 != expected {
            return Err(Error::InvalidArgument(format!(
                "{} texels do not fill an image of {expected} texels",
                texels.len()
            )));
        }
        let staging = Buffer::with_data(&self.gpu, "image upload", texels, vk::BufferUsageFlags::TRANSFER_SRC)?;
        let written = (vk::PipelineStageFlags2::ALL_TRANSFER, vk::AccessFlags2::TRANSFER_WRITE);
        self.transfer_level0(vk::ImageLayout::TRANSFER_DST_OPTIMAL, written, |cmd, region| {
            // SAFETY: the image is in TRANSFER_DST_OPTIMAL; the buffer holds every layer of level 0.
            unsafe {
                self.gpu.device.cmd_copy_buffer_to_image(
                    cmd,
                    staging.raw,
                    self.raw,
                    vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                    region,
                )
            };
        })
    }

    /// Fills every mip level of a 2D image from `levels` (level 0 first, each width × height
    /// texels of that level) through one staging buffer, in one submission that it waits for,
    /// and leaves the image in SHADER_READ_ONLY_OPTIMAL for compute shaders to sample: a static
    /// texture (bound as [`crate::vk::pipeline::Descriptor::Texture`]). The image must be new,
    /// have TRANSFER_DST usage and as many levels as `levels` holds.
    pub fn upload_levels<T: bytemuck::Pod>(&self, levels: &[Vec<T>]) -> Result<()> {
        if levels.len() != self.mip_levels as usize {
            return Err(Error::InvalidArgument(format!(
                "{} levels for an image of {} mip levels",
                levels.len(),
                self.mip_levels
            )));
        }
        let mut regions = Vec::with_capacity(levels.len());
        let mut offset = 0u64;
        for (mip, texels) in (0u32..).zip(levels) {
            let extent = vk::Extent3D {
                width: (self.extent.width >> mip).max(1),
                height: (self.extent.height >> mip).max(1),
                depth: 1,
            };
            if texels.len() as u64 != u64::from(extent.width) * u64::from(extent.height) {
                return Err(Error::InvalidArgument(format!(
                    "{} texels for level {mip} of {} x {}",
                    texels.len(),
                    extent.width,
                    extent.height
                )));
            }
            regions.push(
                vk::BufferImageCopy::default()
                    .buffer_offset(offset)
                    .image_subresource(color_layers(mip))
                    .image_extent(extent),
            );
            offset += (texels.len() * size_of::<T>()) as u64;
        }
        let all: Vec<T> = levels.concat();
        let staging = Buffer::with_data(&self.gpu, "texture staging", &all, vk::BufferUsageFlags::TRANSFER_SRC)?;
        let device = &self.gpu.device;
        self.gpu.submit_and_wait(|cmd| {
            self.record_first_copy(cmd, &staging, &regions);
            let written = (vk::PipelineStageFlags2::ALL_TRANSFER, vk::AccessFlags2::TRANSFER_WRITE);
            let sampled = (vk::PipelineStageFlags2::COMPUTE_SHADER, vk::AccessFlags2::SHADER_SAMPLED_READ);
            let to_sampled = (vk::ImageLayout::TRANSFER_DST_OPTIMAL, vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL);
            super::barrier::image_layout(device, cmd, self.raw, self.mip_levels, to_sampled, written, sampled);
            Ok(())
        })?;
        self.set_layout(vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL);
        Ok(())
    }

    /// Records the first write of this new image: every level to TRANSFER_DST_OPTIMAL (its
    /// contents undefined before), then the copy of `regions` from `staging`, which must hold
    /// them (the image having TRANSFER_DST usage). The image is left in TRANSFER_DST_OPTIMAL,
    /// the transfer's writes not yet made visible.
    pub(crate) fn record_first_copy(&self, cmd: vk::CommandBuffer, staging: &Buffer, regions: &[vk::BufferImageCopy]) {
        let device = &self.gpu.device;
        let none = (vk::PipelineStageFlags2::NONE, vk::AccessFlags2::NONE);
        let written = (vk::PipelineStageFlags2::ALL_TRANSFER, vk::AccessFlags2::TRANSFER_WRITE);
        let to_transfer = (vk::ImageLayout::UNDEFINED, vk::ImageLayout::TRANSFER_DST_OPTIMAL);
        super::barrier::image_layout(device, cmd, self.raw, self.mip_levels, to_transfer, none, written);
        // SAFETY: the caller's regions lie within `staging`; the image is in TRANSFER_DST_OPTIMAL.
        unsafe {
            device.cmd_copy_buffer_to_image(cmd, staging.raw, self.raw, vk::ImageLayout::TRANSFER_DST_OPTIMAL, regions)
        };
    }

    fn level0_texels(&self) -> u64 {
        let e = self.extent;
        u64::from(e.width) * u64::from(e.height) * u64::from(e.depth) * u64::from(self.array_layers)
    }

    /// One submission that moves the image to `layout` for `access`, records `copy` with the
    /// region of every layer of level 0, and returns it to the layout it was in (GENERAL if
    /// never used); waits for it.
    fn transfer_level0(
        &self,
        layout: vk::ImageLayout,
        access: (vk::PipelineStageFlags2, vk::AccessFlags2),
        copy: impl FnOnce(vk::CommandBuffer, &[vk::BufferImageCopy]),
    ) -> Result<()> {
        let device = &self.gpu.device;
        let any =
            (vk::PipelineStageFlags2::ALL_COMMANDS, vk::AccessFlags2::MEMORY_READ | vk::AccessFlags2::MEMORY_WRITE);
        let resting = match self.layout() {
            vk::ImageLayout::UNDEFINED => vk::ImageLayout::GENERAL,
            layout => layout,
        };
        let range = self.subresource_range();
        self.gpu.submit_and_wait(|cmd| {
            super::barrier::image_range_layout(device, cmd, self.raw, range, (self.layout(), layout), any, access);
            let layers = vk::ImageSubresourceLayers::default()
                .aspect_mask(self.aspect())
                .mip_level(0)
                .base_array_layer(0)
                .layer_count(self.array_layers);
            copy(cmd, &[vk::BufferImageCopy::default().image_subresource(layers).image_extent(self.extent)]);
            super::barrier::image_range_layout(device, cmd, self.raw, range, (layout, resting), access, any);
            Ok(())
        })?;
        self.set_layout(resting);
        Ok(())
    }
}

/// The aspect of images of `format`.
pub(crate) fn aspect_of(format: vk::Format) -> vk::ImageAspectFlags {
    match format {
        vk::Format::D16_UNORM | vk::Format::D32_SFLOAT | vk::Format::X8_D24_UNORM_PACK32 => vk::ImageAspectFlags::DEPTH,
        vk::Format::D16_UNORM_S8_UINT | vk::Format::D24_UNORM_S8_UINT | vk::Format::D32_SFLOAT_S8_UINT => {
            vk::ImageAspectFlags::DEPTH | vk::ImageAspectFlags::STENCIL
        }
        _ => vk::ImageAspectFlags::COLOR,
    }
}

/// Makes transfer writes recorded before it readable by the host once the submission completes.
fn transfers_visible_to_host(device: &ash::Device, cmd: vk::CommandBuffer) {
    super::barrier::memory(
        device,
        cmd,
        (vk::PipelineStageFlags2::ALL_TRANSFER, vk::AccessFlags2::TRANSFER_WRITE),
        (vk::PipelineStageFlags2::HOST, vk::AccessFlags2::HOST_READ),
    );
}

/// Mip level `mip` of a single-layer colour image, for copies and blits.
pub(crate) fn color_layers(mip: u32) -> vk::ImageSubresourceLayers {
    vk::ImageSubresourceLayers::default()
        .aspect_mask(vk::ImageAspectFlags::COLOR)
        .mip_level(mip)
        .base_array_layer(0)
        .layer_count(1)
}

impl Drop for Image {
    fn drop(&mut self) {
        if self.allocation.is_none() {
            // The engine's image (Image::from_raw): not voxgi's to destroy.
            return;
        }
        // SAFETY: the owner guarantees the GPU no longer uses the image or its views; a null view
        // (creation failed half-way) is ignored by Vulkan.
        unsafe {
            for &view in &self.layer_views {
                self.gpu.device.destroy_image_view(view, None);
            }
            self.gpu.device.destroy_image_view(self.view, None);
            self.gpu.device.destroy_image(self.raw, None);
        }
        if let Some(allocation) = self.allocation.take() {
            let _ = self.gpu.allocator().free(allocation);
        }
    }
}
