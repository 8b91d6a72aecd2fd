//! Recording and submitting: one command pool with one primary command buffer and one fence, reused
//! for every submission, plus the few transfer commands the renderer records itself.
//!
//! illume renders one frame at a time and reads it back, so each submit waits for its fence: simple,
//! and exactly what headless rendering needs (no frames in flight to overlap with a display). The
//! command buffer and fence are made once and reset for each use instead of allocated per frame.

use super::device::Device;
use crate::error::Result;
use ash::vk;
use std::sync::Arc;

pub struct Commands {
    device: Arc<Device>,
    pool: vk::CommandPool,
    cmd: vk::CommandBuffer,
    fence: vk::Fence,
}

impl Commands {
    pub fn new(device: &Arc<Device>) -> Result<Self> {
        // TRANSIENT: every recording is short-lived (recorded, submitted once, reset).
        let info = vk::CommandPoolCreateInfo::default()
            .queue_family_index(device.queue_family)
            .flags(vk::CommandPoolCreateFlags::TRANSIENT);
        // SAFETY: valid create-info; the pool is destroyed in Drop, after the fence wait in `run`.
        let pool = unsafe { device.raw.create_command_pool(&info, None) }?;
        device.name(pool, "illume command pool");
        let alloc = vk::CommandBufferAllocateInfo::default()
            .command_pool(pool)
            .level(vk::CommandBufferLevel::PRIMARY)
            .command_buffer_count(1);
        // SAFETY: the pool is live; on failure it is destroyed before returning.
        let allocated = unsafe { device.raw.allocate_command_buffers(&alloc) }.and_then(|cmds| {
            // SAFETY: a plain create on a live device.
            unsafe { device.raw.create_fence(&vk::FenceCreateInfo::default(), None) }.map(|fence| (cmds[0], fence))
        });
        let (cmd, fence) = match allocated {
            Ok(pair) => pair,
            Err(e) => {
                // SAFETY: nothing from the pool is in use; destroying it frees its command buffers.
                unsafe { device.raw.destroy_command_pool(pool, None) };
                return Err(e.into());
            }
        };
        device.name(cmd, "illume command buffer");
        device.name(fence, "illume fence");
        Ok(Commands { device: device.clone(), pool, cmd, fence })
    }

    /// Records commands with `record`, submits them and waits until the GPU has finished. `&mut self`:
    /// the pool, its command buffer and the queue need external synchronisation, which the
    /// borrow provides.
    pub fn run<R>(&mut self, name: &str, record: impl FnOnce(vk::CommandBuffer) -> R) -> Result<R> {
        let device = &self.device.raw;
        self.device.name(self.cmd, name);
        let begin = vk::CommandBufferBeginInfo::default().flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT);
        // SAFETY: the previous submission has completed (its fence was waited on), so the pool's
        // command buffer is not in use and may be reset; it is then in the initial state.
        unsafe {
            device.reset_command_pool(self.pool, vk::CommandPoolResetFlags::empty())?;
            device.begin_command_buffer(self.cmd, &begin)?;
        }
        let result = record(self.cmd);
        let cmds = [self.cmd];
        let submit = vk::SubmitInfo::default().command_buffers(&cmds);
        // SAFETY: recording finished; the fence is unsignalled (reset after each wait) and is waited
        // on before the command buffer is touched again.
        unsafe {
            device.end_command_buffer(self.cmd)?;
            device.queue_submit(self.device.queue, &[submit], self.fence)?;
            let waited = device.wait_for_fences(&[self.fence], true, u64::MAX);
            // Reset even after a failed wait, so that the next `run` starts from a clean fence.
            let reset = device.reset_fences(&[self.fence]);
            waited?;
            reset?;
        }
        Ok(result)
    }
}

impl Drop for Commands {
    fn drop(&mut self) {
        // SAFETY: `run` waits for every submission, so neither the command buffer nor the fence is in
        // use; destroying the pool frees its command buffer.
        unsafe {
            self.device.raw.destroy_fence(self.fence, None);
            self.device.raw.destroy_command_pool(self.pool, None);
        }
    }
}

/// Records a copy of the first `size` bytes of `src` into `dst`.
pub fn copy_buffer(device: &Device, cmd: vk::CommandBuffer, src: &super::Buffer, dst: &super::Buffer, size: u64) {
    let region = vk::BufferCopy { src_offset: 0, dst_offset: 0, size };
    // SAFETY: `cmd` is recording; both buffers are live until the submission completes and hold at
    // least `size` bytes (the caller sized them).
    unsafe { device.raw.cmd_copy_buffer(cmd, src.raw, dst.raw, &[region]) };
}

/// Records a copy of a whole image (in TRANSFER_SRC_OPTIMAL) into a buffer, rows tightly packed.
pub fn copy_image_to_buffer(device: &Device, cmd: vk::CommandBuffer, image: &super::Image, buffer: &super::Buffer) {
    // buffer_row_length 0: rows as long as the image is wide.
    let region = vk::BufferImageCopy::default()
        .image_subresource(vk::ImageSubresourceLayers {
            aspect_mask: image.aspect(),
            mip_level: 0,
            base_array_layer: 0,
            layer_count: 1,
        })
        .image_extent(vk::Extent3D { width: image.extent.width, height: image.extent.height, depth: 1 });
    // SAFETY: `cmd` is recording; the buffer holds width × height texels of the image's format.
    unsafe { device.raw.cmd_copy_image_to_buffer(cmd, image.raw, vk::ImageLayout::TRANSFER_SRC_OPTIMAL, buffer.raw, &[region]) };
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
