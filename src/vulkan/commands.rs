//! Recording and submitting: one command pool with one primary command buffer and one fence, reused
//! for every submission, plus the few transfer commands the renderer records itself.
//!
//! illume renders one frame at a time and reads it back, so each submit waits for its fence: simple,
//! and exactly what headless rendering needs (no frames in flight to overlap with a display). The
//! command buffer and fence are made once and reset for each use instead of allocated per frame.

use super::device::Device;
use super::faults::Call;
use crate::error::{Error, Result};
use ash::vk;
use std::sync::Arc;
use std::time::{Duration, Instant};

/// How long a submission may run before the device counts as hung, unless the context says
/// otherwise (`ContextOptions::fence_timeout`). Generous: the longest frame the test suite and the
/// benchmarks make on lavapipe (2 cores) takes seconds, but a 16384² frame with thousands of
/// lights takes minutes there, and a wrong timeout would fail a good render.
pub const DEFAULT_FENCE_TIMEOUT: Duration = Duration::from_secs(30 * 60);

pub struct Commands {
    device: Arc<Device>,
    pool: vk::CommandPool,
    cmd: vk::CommandBuffer,
    fence: vk::Fence,
    timeout: Duration,
    /// The name of a submission whose fence was not seen to signal (its wait timed out or failed):
    /// the command buffer and the fence may still be in use, so the pool must not be reset
    /// (VUID-vkResetCommandPool-commandPool-00040) nor the fence reset or resubmitted until a wait
    /// sees it signal.
    pending: Option<String>,
    /// Host time from the last submission to its fence (the timing of last resort).
    last: Duration,
}

impl Commands {
    pub fn new(device: &Arc<Device>) -> Result<Self> {
        Commands::with_timeout(device, DEFAULT_FENCE_TIMEOUT)
    }

    /// As `new`, waiting at most `timeout` for each submission.
    pub fn with_timeout(device: &Arc<Device>, timeout: Duration) -> Result<Self> {
        // Built from null handles: an error drops the half-made value, whose Drop destroys what
        // was made (null handles are ignored).
        let mut commands = Commands {
            device: device.clone(),
            pool: vk::CommandPool::null(),
            cmd: vk::CommandBuffer::null(),
            fence: vk::Fence::null(),
            timeout,
            pending: None,
            last: Duration::ZERO,
        };
        // TRANSIENT: every recording is short-lived (recorded, submitted once, reset).
        let info = vk::CommandPoolCreateInfo::default()
            .queue_family_index(device.queue_family)
            .flags(vk::CommandPoolCreateFlags::TRANSIENT);
        // SAFETY: valid create-info; the pool is destroyed in Drop, after the fence wait in `run`.
        commands.pool = device.create("vkCreateCommandPool", || unsafe { device.raw.create_command_pool(&info, None) })?;
        device.name(commands.pool, "illume command pool");
        let alloc = vk::CommandBufferAllocateInfo::default()
            .command_pool(commands.pool)
            .level(vk::CommandBufferLevel::PRIMARY)
            .command_buffer_count(1);
        // SAFETY: the pool is live; its command buffers are freed with it.
        commands.cmd = device.create("vkAllocateCommandBuffers", || unsafe { device.raw.allocate_command_buffers(&alloc) })?[0];
        // SAFETY: a plain create on a live device; destroyed in Drop.
        commands.fence =
            device.create("vkCreateFence", || unsafe { device.raw.create_fence(&vk::FenceCreateInfo::default(), None) })?;
        device.name(commands.cmd, "illume command buffer");
        device.name(commands.fence, "illume fence");
        Ok(commands)
    }

    /// Records commands with `record`, submits them and waits until the GPU has finished. `&mut self`:
    /// the pool and its command buffer need external synchronisation, which the borrow provides
    /// (the queue's is its mutex in Device). `run` returns only once the fence was seen to signal,
    /// or with the device marked lost or hung: callers drop, reset and reuse what the submission
    /// used as soon as it returns, Ok or not. A wait that fails otherwise (out of memory) is
    /// therefore tried again until the timeout; a wait longer than the timeout marks the device
    /// hung: the submission may still be running, so nothing of it is reused.
    pub fn run<R>(&mut self, name: &str, record: impl FnOnce(vk::CommandBuffer) -> R) -> Result<R> {
        self.device.alive()?;
        if let Some(before) = &self.pending {
            // Unreachable while `wait` keeps its promise (a pending submission marks the device
            // lost or hung, refused above).
            return Err(Error::Internal(format!(
                "{name}: {before} was not seen to finish, and resetting its command pool would violate \
                 VUID-vkResetCommandPool-commandPool-00040"
            )));
        }
        let device = &self.device.raw;
        self.device.name(self.cmd, name);
        let begin = vk::CommandBufferBeginInfo::default().flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT);
        // SAFETY: no submission is pending (checked above: the previous one's fence was seen to
        // signal, or it was never submitted), so the pool's command buffer is not in use and may
        // be reset.
        unsafe {
            self.device.vk("vkResetCommandPool", device.reset_command_pool(self.pool, vk::CommandPoolResetFlags::empty()))?;
            self.device.vk("vkBeginCommandBuffer", device.begin_command_buffer(self.cmd, &begin))?;
        }
        let result = record(self.cmd);
        // SAFETY: recording finished.
        self.device.vk("vkEndCommandBuffer", unsafe { device.end_command_buffer(self.cmd) })?;
        let cmds = [self.cmd];
        let submit = vk::SubmitInfo::default().command_buffers(&cmds);
        let start = Instant::now();
        self.device.submit(&[submit], self.fence)?;
        self.pending = Some(name.to_string());
        self.wait(name, start)?;
        self.last = start.elapsed();
        log::debug!("{name}: {:.1} ms from submission to fence", self.last.as_secs_f64() * 1e3);
        Ok(result)
    }

    /// Waits for the fence of the submission `name`, made at `start`, until the timeout; once it
    /// signalled, resets it and clears `pending`. A failed wait (VK_ERROR_OUT_OF_HOST_MEMORY or
    /// _DEVICE_MEMORY, which say nothing of the GPU's work) is retried, pausing a little longer each
    /// time; a wait past the timeout marks the device hung, VK_ERROR_DEVICE_LOST lost.
    fn wait(&mut self, name: &str, start: Instant) -> Result<()> {
        let deadline = start.checked_add(self.timeout);
        let mut pause = Duration::from_millis(1);
        loop {
            let left = deadline
                .map_or(u64::MAX, |d| d.saturating_duration_since(Instant::now()).as_nanos().min(u64::MAX as u128) as u64);
            let waited = match self.device.faults.injected("vkWaitForFences", Call::Wait) {
                Some(injected) => Err(injected),
                // SAFETY: the fence belongs to this device and was submitted with the work.
                None => unsafe { self.device.raw.wait_for_fences(&[self.fence], true, left) },
            };
            match waited {
                Ok(()) => {
                    self.pending = None;
                    // SAFETY: the fence has signalled and is no longer used by any submission.
                    return self.device.vk("vkResetFences", unsafe { self.device.raw.reset_fences(&[self.fence]) });
                }
                Err(vk::Result::ERROR_DEVICE_LOST) => {
                    return Err(self.device.error("vkWaitForFences", vk::Result::ERROR_DEVICE_LOST))
                }
                Err(e) if e != vk::Result::TIMEOUT && deadline.is_none_or(|d| Instant::now() + pause < d) => {
                    log::warn!("{name}: vkWaitForFences failed with {e:?}; waiting again in {pause:?}");
                    std::thread::sleep(pause);
                    pause = (pause * 2).min(Duration::from_millis(100));
                }
                // Timed out, or still failing at the timeout: the submission was not seen to finish.
                Err(_) => {
                    self.device.set_hung(name, self.timeout);
                    return Err(Error::Timeout { what: name.to_string(), timeout: self.timeout });
                }
            }
        }
    }

    /// Host wall-clock time from the last submission to its fence signalling.
    pub fn last_duration(&self) -> Duration {
        self.last
    }
}

impl Drop for Commands {
    fn drop(&mut self) {
        // A submission that timed out may still be running: its command buffer and fence stay
        // (Device::hung). One whose wait failed otherwise (device loss) may be destroyed.
        if self.pending.is_some() && self.device.hung() {
            return;
        }
        // SAFETY: no submission uses the command buffer or the fence any more (waited above, or by
        // `run`); destroying the pool frees its command buffer. Null handles are ignored.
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

/// Rows of one mip level of an image, tightly packed in a buffer from `offset`: a level whole, or
/// the part of it that one staging buffer's worth holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct LevelRows {
    /// Where the first row starts in the buffer.
    pub offset: u64,
    pub level: u32,
    /// The first row's index in the level, and how many rows follow it.
    pub first_row: u32,
    pub rows: u32,
}

/// Records copies of rows of `image`'s mip levels from a buffer into the image (in
/// TRANSFER_DST_OPTIMAL), each part as [`LevelRows`] places it.
pub fn copy_buffer_to_mips(
    device: &Device,
    cmd: vk::CommandBuffer,
    buffer: &super::Buffer,
    image: &super::Image,
    parts: &[LevelRows],
) {
    let regions: Vec<vk::BufferImageCopy> = parts
        .iter()
        .map(|p| vk::BufferImageCopy {
            buffer_offset: p.offset,
            buffer_row_length: 0,
            buffer_image_height: 0,
            image_subresource: vk::ImageSubresourceLayers {
                aspect_mask: image.aspect(),
                mip_level: p.level,
                base_array_layer: 0,
                layer_count: 1,
            },
            image_offset: vk::Offset3D { x: 0, y: p.first_row as i32, z: 0 },
            image_extent: vk::Extent3D { width: (image.extent.width >> p.level).max(1), height: p.rows, depth: 1 },
        })
        .collect();
    if regions.is_empty() {
        return;
    }
    // SAFETY: `cmd` is recording; the buffer holds each part's rows at its offset (the caller
    // packed them), the image has those levels and rows and is in TRANSFER_DST_OPTIMAL; both
    // outlive the submission.
    unsafe { device.raw.cmd_copy_buffer_to_image(cmd, buffer.raw, image.raw, vk::ImageLayout::TRANSFER_DST_OPTIMAL, &regions) };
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
