//! Command pool, command-buffer recording and a submit that waits on a fence.
//!
//! illume renders one frame at a time and reads it back, so each submit waits for its fence: simple,
//! and exactly what headless batch rendering needs (no frames in flight to overlap with a display).

use super::device::Device;
use crate::error::Result;
use ash::vk;
use std::sync::Arc;

pub struct CommandPool {
    device: Arc<Device>,
    pool: vk::CommandPool,
}

impl CommandPool {
    pub fn new(device: &Arc<Device>) -> Result<Self> {
        // TRANSIENT: each command buffer is recorded once, submitted once and freed.
        let info = vk::CommandPoolCreateInfo::default()
            .queue_family_index(device.queue_family)
            .flags(vk::CommandPoolCreateFlags::TRANSIENT);
        // SAFETY: valid create-info; destroyed in Drop.
        let pool = unsafe { device.raw.create_command_pool(&info, None) }?;
        device.name(pool, "illume command pool");
        Ok(CommandPool { device: device.clone(), pool })
    }

    /// Records commands with `record`, submits them and waits until the GPU has finished.
    pub fn run<R>(&self, name: &str, record: impl FnOnce(vk::CommandBuffer) -> R) -> Result<R> {
        let device = &self.device.raw;
        let alloc = vk::CommandBufferAllocateInfo::default()
            .command_pool(self.pool)
            .level(vk::CommandBufferLevel::PRIMARY)
            .command_buffer_count(1);
        // SAFETY: the pool is live and used from one thread at a time (&self on a non-Sync use pattern:
        // the renderer records one frame at a time).
        let cmd = unsafe { device.allocate_command_buffers(&alloc) }?[0];
        self.device.name(cmd, name);
        let begin = vk::CommandBufferBeginInfo::default().flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT);
        // SAFETY: a freshly allocated command buffer in the initial state.
        unsafe { device.begin_command_buffer(cmd, &begin) }?;
        let result = record(cmd);
        let fence_info = vk::FenceCreateInfo::default();
        // SAFETY: recording finished; the fence is waited on and destroyed before returning, and the
        // command buffer is freed only after the fence signals (the GPU is done with it).
        unsafe {
            device.end_command_buffer(cmd)?;
            let fence = device.create_fence(&fence_info, None)?;
            self.device.name(fence, &format!("{name} fence"));
            let cmds = [cmd];
            let submit = vk::SubmitInfo::default().command_buffers(&cmds);
            let submitted = device.queue_submit(self.device.queue, &[submit], fence);
            let waited = submitted.and_then(|_| device.wait_for_fences(&[fence], true, u64::MAX));
            device.destroy_fence(fence, None);
            device.free_command_buffers(self.pool, &cmds);
            waited?;
        }
        Ok(result)
    }
}

impl Drop for CommandPool {
    fn drop(&mut self) {
        // SAFETY: every command buffer from this pool has completed (run() waits) and been freed.
        unsafe { self.device.raw.destroy_command_pool(self.pool, None) };
    }
}

/// Records a copy of the first `size` bytes of `src` into `dst`.
pub fn copy_buffer(device: &Device, cmd: vk::CommandBuffer, src: &super::Buffer, dst: &super::Buffer, size: u64) {
    let region = vk::BufferCopy { src_offset: 0, dst_offset: 0, size };
    // SAFETY: `cmd` is recording; both buffers are live until the submission completes and hold at
    // least `size` bytes (the caller sized them).
    unsafe { device.raw.cmd_copy_buffer(cmd, src.raw, dst.raw, &[region]) };
}

/// Records a clear of every texel of the colour image `image`, which is in `layout` (GENERAL or
/// TRANSFER_DST_OPTIMAL, the layouts vkCmdClearColorImage accepts), to `rgba`.
pub fn clear_color_image(device: &Device, cmd: vk::CommandBuffer, image: &super::Image, layout: vk::ImageLayout, rgba: [f32; 4]) {
    let color = vk::ClearColorValue { float32: rgba };
    let range = super::memory::full_range(vk::ImageAspectFlags::COLOR);
    // SAFETY: `cmd` is recording outside a render pass; the image is live until the submission
    // completes, was created with TRANSFER_DST usage and is in `layout`.
    unsafe { device.raw.cmd_clear_color_image(cmd, image.raw, layout, &color, &[range]) };
}
