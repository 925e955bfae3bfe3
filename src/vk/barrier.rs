//! Synchronization2 barrier helpers: the pass list ([`super::PassList`]) derives each barrier
//! from the passes' declared uses and records it with these; image uploads and one-shot copies
//! use them directly.

use ash::vk;

/// All mip levels of a single-layer colour image.
pub(crate) fn color_range(mip_levels: u32) -> vk::ImageSubresourceRange {
    vk::ImageSubresourceRange::default()
        .aspect_mask(vk::ImageAspectFlags::COLOR)
        .base_mip_level(0)
        .level_count(mip_levels)
        .base_array_layer(0)
        .layer_count(1)
}

/// A global memory dependency: writes in `src` become visible to accesses in `dst`.
pub fn memory(
    device: &ash::Device,
    cmd: vk::CommandBuffer,
    src: (vk::PipelineStageFlags2, vk::AccessFlags2),
    dst: (vk::PipelineStageFlags2, vk::AccessFlags2),
) {
    let barrier = [vk::MemoryBarrier2::default()
        .src_stage_mask(src.0)
        .src_access_mask(src.1)
        .dst_stage_mask(dst.0)
        .dst_access_mask(dst.1)];
    let info = vk::DependencyInfo::default().memory_barriers(&barrier);
    // SAFETY: cmd is recording on this device; the barrier arrays live through the call.
    unsafe { device.cmd_pipeline_barrier2(cmd, &info) };
}

/// A layout transition of every mip level of a colour image, with its memory dependency.
pub fn image_layout(
    device: &ash::Device,
    cmd: vk::CommandBuffer,
    image: vk::Image,
    mip_levels: u32,
    layouts: (vk::ImageLayout, vk::ImageLayout),
    src: (vk::PipelineStageFlags2, vk::AccessFlags2),
    dst: (vk::PipelineStageFlags2, vk::AccessFlags2),
) {
    image_mips_layout(device, cmd, image, (0, mip_levels), layouts, src, dst);
}

/// Like [`image_layout`], for mip levels `first..first + count` only.
pub fn image_mips_layout(
    device: &ash::Device,
    cmd: vk::CommandBuffer,
    image: vk::Image,
    (first, count): (u32, u32),
    layouts: (vk::ImageLayout, vk::ImageLayout),
    src: (vk::PipelineStageFlags2, vk::AccessFlags2),
    dst: (vk::PipelineStageFlags2, vk::AccessFlags2),
) {
    image_range_layout(device, cmd, image, color_range(count).base_mip_level(first), layouts, src, dst);
}

/// A layout transition of the subresources `range` of an image, with its memory dependency.
pub fn image_range_layout(
    device: &ash::Device,
    cmd: vk::CommandBuffer,
    image: vk::Image,
    range: vk::ImageSubresourceRange,
    layouts: (vk::ImageLayout, vk::ImageLayout),
    src: (vk::PipelineStageFlags2, vk::AccessFlags2),
    dst: (vk::PipelineStageFlags2, vk::AccessFlags2),
) {
    let barrier = [vk::ImageMemoryBarrier2::default()
        .src_stage_mask(src.0)
        .src_access_mask(src.1)
        .dst_stage_mask(dst.0)
        .dst_access_mask(dst.1)
        .old_layout(layouts.0)
        .new_layout(layouts.1)
        .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
        .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
        .image(image)
        .subresource_range(range)];
    let info = vk::DependencyInfo::default().image_memory_barriers(&barrier);
    // SAFETY: cmd is recording on this device; the barrier arrays live through the call.
    unsafe { device.cmd_pipeline_barrier2(cmd, &info) };
}
