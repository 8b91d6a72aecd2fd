//! Pipeline barriers (synchronization2). Each helper records one barrier and its call site says why.

use super::device::Device;
use super::memory::{full_range, Image};
use ash::vk;

/// One image layout transition with its memory dependency.
pub struct ImageTransition<'a> {
    pub image: &'a Image,
    pub from: (vk::PipelineStageFlags2, vk::AccessFlags2, vk::ImageLayout),
    pub to: (vk::PipelineStageFlags2, vk::AccessFlags2, vk::ImageLayout),
}

/// Records image transitions in one vkCmdPipelineBarrier2 (one barrier call, many images).
pub fn images(device: &Device, cmd: vk::CommandBuffer, transitions: &[ImageTransition]) {
    let barriers: Vec<vk::ImageMemoryBarrier2> = transitions
        .iter()
        .map(|t| {
            vk::ImageMemoryBarrier2::default()
                .src_stage_mask(t.from.0)
                .src_access_mask(t.from.1)
                .old_layout(t.from.2)
                .dst_stage_mask(t.to.0)
                .dst_access_mask(t.to.1)
                .new_layout(t.to.2)
                .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
                .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
                .image(t.image.raw)
                .subresource_range(full_range(t.image.aspect()))
        })
        .collect();
    let dep = vk::DependencyInfo::default().image_memory_barriers(&barriers);
    // SAFETY: `cmd` is recording; the images are live for the command buffer's lifetime.
    unsafe { device.raw.cmd_pipeline_barrier2(cmd, &dep) };
}

/// A global memory barrier (buffers need no layout, so a memory barrier covers them).
pub fn memory(
    device: &Device,
    cmd: vk::CommandBuffer,
    from: (vk::PipelineStageFlags2, vk::AccessFlags2),
    to: (vk::PipelineStageFlags2, vk::AccessFlags2),
) {
    let barrier =
        [vk::MemoryBarrier2::default().src_stage_mask(from.0).src_access_mask(from.1).dst_stage_mask(to.0).dst_access_mask(to.1)];
    let dep = vk::DependencyInfo::default().memory_barriers(&barrier);
    // SAFETY: `cmd` is recording.
    unsafe { device.raw.cmd_pipeline_barrier2(cmd, &dep) };
}
