//! The window's surface and swapchain: FIFO present, images that frames are blitted into (and
//! copied out of, for screenshots), one "rendered" semaphore per image.

use anyhow::{Context as _, bail};
use ash::vk;
use voxgi::vk::Gpu;

/// Swapchain formats whose bytes are the display image's bytes: voxgi's display image holds
/// sRGB-encoded values in a UNORM format, so an sRGB swapchain would encode them twice.
const PRESENTABLE_FORMATS: [vk::Format; 3] =
    [vk::Format::B8G8R8A8_UNORM, vk::Format::R8G8B8A8_UNORM, vk::Format::A8B8G8R8_UNORM_PACK32];

/// One image more than the driver's minimum, so acquiring rarely waits on the presentation engine.
const EXTRA_IMAGES: u32 = 1;

/// A swapchain and what belongs to each of its images.
pub struct Swapchain {
    loader: ash::khr::swapchain::Device,
    pub handle: vk::SwapchainKHR,
    pub images: Vec<vk::Image>,
    pub format: vk::Format,
    pub extent: vk::Extent2D,
    /// Signalled by the frame that rendered into image i, waited on by its present.
    pub rendered: Vec<vk::Semaphore>,
    /// Whether the images can be copied from (screenshots).
    pub readable: bool,
}

impl Swapchain {
    /// A swapchain of `surface` at `size` (the window's inner size), replacing `old` if given.
    /// The caller must make sure the GPU is done with `old`'s images before destroying it.
    pub fn new(
        gpu: &Gpu,
        surface_loader: &ash::khr::surface::Instance,
        surface: vk::SurfaceKHR,
        size: (u32, u32),
        old: Option<&Swapchain>,
    ) -> anyhow::Result<Self> {
        // SAFETY: the surface belongs to the instance the device was created from.
        let (supported, caps, formats) = unsafe {
            (
                surface_loader.get_physical_device_surface_support(
                    gpu.physical_device,
                    gpu.queue_family_index,
                    surface,
                )?,
                surface_loader.get_physical_device_surface_capabilities(gpu.physical_device, surface)?,
                surface_loader.get_physical_device_surface_formats(gpu.physical_device, surface)?,
            )
        };
        if !supported {
            bail!("the device's queue family {} cannot present to this window", gpu.queue_family_index);
        }
        let Some(surface_format) =
            PRESENTABLE_FORMATS.iter().find_map(|wanted| formats.iter().find(|f| f.format == *wanted))
        else {
            bail!(
                "the window offers none of the 8-bit UNORM formats {PRESENTABLE_FORMATS:?} (it offers {:?})",
                formats.iter().map(|f| f.format).collect::<Vec<_>>()
            );
        };
        // SAFETY: plain format query.
        let features =
            unsafe { gpu.instance.get_physical_device_format_properties(gpu.physical_device, surface_format.format) };
        if !features.optimal_tiling_features.contains(vk::FormatFeatureFlags::BLIT_DST) {
            bail!("the swapchain format {:?} cannot be blitted into on this device", surface_format.format);
        }
        if !caps.supported_usage_flags.contains(vk::ImageUsageFlags::TRANSFER_DST) {
            bail!("the window's images cannot be transfer destinations (usage {:?})", caps.supported_usage_flags);
        }
        let readable = caps.supported_usage_flags.contains(vk::ImageUsageFlags::TRANSFER_SRC);
        let usage = vk::ImageUsageFlags::TRANSFER_DST
            | if readable { vk::ImageUsageFlags::TRANSFER_SRC } else { vk::ImageUsageFlags::empty() };
        let extent = if caps.current_extent.width != u32::MAX {
            caps.current_extent
        } else {
            vk::Extent2D {
                width: size.0.clamp(caps.min_image_extent.width, caps.max_image_extent.width),
                height: size.1.clamp(caps.min_image_extent.height, caps.max_image_extent.height),
            }
        };
        let mut image_count = caps.min_image_count + EXTRA_IMAGES;
        if caps.max_image_count > 0 {
            image_count = image_count.min(caps.max_image_count);
        }
        let alpha = [
            vk::CompositeAlphaFlagsKHR::OPAQUE,
            vk::CompositeAlphaFlagsKHR::INHERIT,
            vk::CompositeAlphaFlagsKHR::PRE_MULTIPLIED,
            vk::CompositeAlphaFlagsKHR::POST_MULTIPLIED,
        ]
        .into_iter()
        .find(|a| caps.supported_composite_alpha.contains(*a))
        .context("the window supports no composite alpha mode")?;
        let info = vk::SwapchainCreateInfoKHR::default()
            .surface(surface)
            .min_image_count(image_count)
            .image_format(surface_format.format)
            .image_color_space(surface_format.color_space)
            .image_extent(extent)
            .image_array_layers(1)
            .image_usage(usage)
            .image_sharing_mode(vk::SharingMode::EXCLUSIVE)
            .pre_transform(caps.current_transform)
            .composite_alpha(alpha)
            // FIFO: always available, paced by the display, no tearing.
            .present_mode(vk::PresentModeKHR::FIFO)
            .clipped(true)
            .old_swapchain(old.map_or(vk::SwapchainKHR::null(), |o| o.handle));
        let loader = ash::khr::swapchain::Device::new(&gpu.instance, &gpu.device);
        // SAFETY: valid surface and create info; `old` (if any) is retired by this call.
        let handle = unsafe { loader.create_swapchain(&info, None) }.context("vkCreateSwapchainKHR")?;
        let mut swapchain = Self {
            loader,
            handle,
            images: Vec::new(),
            format: surface_format.format,
            extent,
            rendered: Vec::new(),
            readable,
        };
        // SAFETY: the swapchain was just created.
        swapchain.images =
            unsafe { swapchain.loader.get_swapchain_images(handle) }.context("vkGetSwapchainImagesKHR")?;
        for _ in 0..swapchain.images.len() {
            // SAFETY: valid device; destroyed with the swapchain.
            let semaphore = unsafe { gpu.device.create_semaphore(&vk::SemaphoreCreateInfo::default(), None) }
                .context("vkCreateSemaphore")?;
            swapchain.rendered.push(semaphore);
        }
        Ok(swapchain)
    }

    /// The next image to render into, signalling `acquired` when it may be written. `Ok(None)`:
    /// the swapchain no longer matches the window and must be recreated.
    pub fn acquire(&self, acquired: vk::Semaphore) -> anyhow::Result<Option<(u32, bool)>> {
        // SAFETY: the semaphore is unsignalled (its last wait was submitted) and not in use.
        match unsafe { self.loader.acquire_next_image(self.handle, u64::MAX, acquired, vk::Fence::null()) } {
            Ok((index, suboptimal)) => Ok(Some((index, suboptimal))),
            Err(vk::Result::ERROR_OUT_OF_DATE_KHR) => Ok(None),
            Err(e) => Err(e).context("vkAcquireNextImageKHR"),
        }
    }

    /// Presents image `index` once its frame signalled `rendered[index]`; returns whether the
    /// swapchain must be recreated (out of date or suboptimal).
    pub fn present(&self, queue: vk::Queue, index: u32) -> anyhow::Result<bool> {
        let waits = [self.rendered[index as usize]];
        let swapchains = [self.handle];
        let indices = [index];
        let info =
            vk::PresentInfoKHR::default().wait_semaphores(&waits).swapchains(&swapchains).image_indices(&indices);
        // SAFETY: the image was acquired and its frame submitted with `rendered[index]`.
        match unsafe { self.loader.queue_present(queue, &info) } {
            Ok(suboptimal) => Ok(suboptimal),
            Err(vk::Result::ERROR_OUT_OF_DATE_KHR) => Ok(true),
            Err(e) => Err(e).context("vkQueuePresentKHR"),
        }
    }

    /// Destroys the swapchain and its semaphores; the GPU must be done with them.
    pub fn destroy(&mut self, device: &ash::Device) {
        // SAFETY: the caller waited for the queue to be idle, so no submission or present uses them.
        unsafe {
            for &semaphore in &self.rendered {
                device.destroy_semaphore(semaphore, None);
            }
            self.loader.destroy_swapchain(self.handle, None);
        }
        self.rendered.clear();
        self.images.clear();
        self.handle = vk::SwapchainKHR::null();
    }
}
