//! A command buffer that is recorded, submitted and waited for again and again: the standalone
//! tools' uploads, readbacks and frames ([`super::Gpu::submit_and_wait`]) and the host-timed pass
//! list submit through it.
//!
//! Kept and reset rather than created and destroyed per submission. The Khronos validation layer
//! (Vulkan-ValidationLayers 1.3.239) keeps a record of every command buffer, and of its debug
//! labels, until the command buffer is destroyed: with a command pool destroyed after every
//! submission, its records grew 312 KiB a frame under synchronization validation, and its label
//! tracking corrupted the heap in long runs (`tests/host_memory.rs`). A
//! command buffer that lives as long as its owner is never destroyed mid-run.

use ash::vk;

use crate::error::{Result, VkResultExt};

/// A transient command pool with one primary command buffer and a fence.
pub(crate) struct OneShot {
    pool: vk::CommandPool,
    cmd: vk::CommandBuffer,
    fence: vk::Fence,
}

impl OneShot {
    /// A pool for `queue_family_index` with its command buffer, and an unsignalled fence.
    pub(crate) fn new(device: &ash::Device, queue_family_index: u32) -> Result<Self> {
        let pool_info = vk::CommandPoolCreateInfo::default()
            .queue_family_index(queue_family_index)
            .flags(vk::CommandPoolCreateFlags::TRANSIENT);
        // SAFETY: valid device and create info; the pool is destroyed in `destroy` or below.
        let pool = unsafe { device.create_command_pool(&pool_info, None) }.vk("vkCreateCommandPool")?;
        let alloc_info = vk::CommandBufferAllocateInfo::default()
            .command_pool(pool)
            .level(vk::CommandBufferLevel::PRIMARY)
            .command_buffer_count(1);
        // SAFETY: the pool was just created on this device.
        let cmd = match unsafe { device.allocate_command_buffers(&alloc_info) }.vk("vkAllocateCommandBuffers") {
            Ok(cmds) => cmds[0],
            Err(e) => {
                // SAFETY: the pool holds nothing that was submitted.
                unsafe { device.destroy_command_pool(pool, None) };
                return Err(e);
            }
        };
        // SAFETY: valid device; the fence is destroyed in `destroy`.
        match unsafe { device.create_fence(&vk::FenceCreateInfo::default(), None) }.vk("vkCreateFence") {
            Ok(fence) => Ok(Self { pool, cmd, fence }),
            Err(e) => {
                // SAFETY: as above.
                unsafe { device.destroy_command_pool(pool, None) };
                Err(e)
            }
        }
    }

    /// Resets the pool (whatever an earlier, possibly failed, recording left) and begins the
    /// command buffer for one submission.
    pub(crate) fn begin(&self, device: &ash::Device) -> Result<vk::CommandBuffer> {
        // SAFETY: the command buffer is not pending: every submission was waited for.
        unsafe { device.reset_command_pool(self.pool, vk::CommandPoolResetFlags::empty()) }.vk("vkResetCommandPool")?;
        let begin = vk::CommandBufferBeginInfo::default().flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT);
        // SAFETY: the command buffer is in the initial state after the reset.
        unsafe { device.begin_command_buffer(self.cmd, &begin) }.vk("vkBeginCommandBuffer")?;
        Ok(self.cmd)
    }

    /// Ends the command buffer begun by [`OneShot::begin`].
    pub(crate) fn end(&self, device: &ash::Device) -> Result<()> {
        // SAFETY: the command buffer is recording.
        unsafe { device.end_command_buffer(self.cmd) }.vk("vkEndCommandBuffer")
    }

    /// Submits the ended command buffer to `queue` and waits for it; the fence is unsignalled
    /// again for the next submission. An error from the wait leaves the submission pending, so
    /// the caller must not use this again (nor destroy it).
    pub(crate) fn submit_and_wait(&self, device: &ash::Device, queue: vk::Queue) -> Result<()> {
        let cmds = [self.cmd];
        let submit = vk::SubmitInfo::default().command_buffers(&cmds);
        // SAFETY: the command buffer is executable and the fence unsignalled; `queue` belongs
        // to the device, and the wait ends the submission before anything it uses is released.
        unsafe {
            device.queue_submit(queue, &[submit], self.fence).vk("vkQueueSubmit")?;
            device.wait_for_fences(&[self.fence], true, u64::MAX).vk("vkWaitForFences")?;
            device.reset_fences(&[self.fence]).vk("vkResetFences")
        }
    }

    /// Destroys the pool, its command buffer and the fence; nothing may be pending.
    pub(crate) fn destroy(&self, device: &ash::Device) {
        // SAFETY: the owner guarantees that no submission of the command buffer is pending.
        unsafe {
            device.destroy_fence(self.fence, None);
            device.destroy_command_pool(self.pool, None);
        }
    }
}
