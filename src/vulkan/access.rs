//! Barriers from declared accesses (in the spirit of Tobias Hector's simple_vulkan_synchronization
//! and kajiya's vk_sync): a pass says how it uses each image and buffer — an [`Access`] — and
//! [`Tracker`] turns each resource's previous access and next access into the pipeline barrier
//! between them. One table ([`Access::info`]) maps an access to its pipeline stages, memory access
//! flags and image layout; nothing else in illume types those three by hand, and no "from" side is
//! ever written: the tracker remembers it.
//!
//! The rules a barrier follows (Vulkan spec, "Synchronization and Cache Control"):
//! - after a write, the next access waits for it and sees its memory (an execution dependency plus
//!   making the write available and visible): read-after-write and write-after-write;
//! - after reads, a write waits for them to finish (execution dependency only): write-after-read;
//! - reads after reads need nothing, unless the image changes layout;
//! - a layout transition is itself a write, so it needs all of the above on both sides.

use super::device::Device;
use super::memory::{full_range, Buffer, Image};
use ash::vk;
use std::collections::HashMap;
use vk::{AccessFlags2 as A, ImageLayout as L, PipelineStageFlags2 as S};

/// How a pass uses an image or a buffer.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Access {
    /// Not yet used in this frame: an image's contents are undefined (and may be discarded).
    Nothing,
    /// Read by vertex input as vertex attributes and indices (a vertex and index buffer).
    VertexInput,
    /// Read as a storage buffer by the vertex shader (Gouraud's vertex colours).
    VertexShaderReadStorage,
    /// Read as a storage buffer by the fragment shader (flat's triangle colours, materials, lights).
    FragmentShaderReadStorage,
    /// Read as storage buffers by both raster stages (the colour raster pass's bindings).
    GraphicsShaderReadStorage,
    /// Written as a colour attachment whose previous contents are cleared or ignored
    /// (LOAD_OP_CLEAR / DONT_CARE).
    ColorAttachmentWrite,
    /// Loaded and written as a colour attachment (LOAD_OP_LOAD): reading the old contents is a
    /// COLOR_ATTACHMENT_READ, which the previous writer's barrier must make visible.
    ColorAttachmentReadWrite,
    /// Depth-tested and written as the depth attachment (the early and late fragment tests read
    /// and write it).
    DepthAttachmentReadWrite,
    /// Sampled by the fragment shader (textures), in SHADER_READ_ONLY_OPTIMAL.
    FragmentShaderSampledRead,
    /// Read by a compute shader as a storage image or a storage or uniform buffer.
    ComputeShaderRead,
    /// Written by a compute shader as a storage image or buffer.
    ComputeShaderWrite,
    /// Read and written by a compute shader as a storage image (each invocation its own texel).
    ComputeShaderReadWrite,
    /// The source of a copy.
    TransferRead,
    /// The destination of a copy.
    TransferWrite,
    /// Cleared by vkCmdClearColorImage in the GENERAL layout, so that the compute writes which
    /// follow need no layout transition.
    ClearGeneral,
    /// Read by the host after the frame's fence.
    HostRead,
}

/// What an access means to Vulkan: the stages it happens in, its memory access flags, and the
/// layout an image must be in for it (UNDEFINED for [`Access::Nothing`]; ignored for buffers).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct AccessInfo {
    pub stages: vk::PipelineStageFlags2,
    pub access: vk::AccessFlags2,
    pub layout: vk::ImageLayout,
}

impl Access {
    /// The one table.
    pub const fn info(self) -> AccessInfo {
        let (stages, access, layout) = match self {
            Access::Nothing => (S::NONE, A::NONE, L::UNDEFINED),
            Access::VertexInput => (
                S::from_raw(S::VERTEX_ATTRIBUTE_INPUT.as_raw() | S::INDEX_INPUT.as_raw()),
                A::from_raw(A::VERTEX_ATTRIBUTE_READ.as_raw() | A::INDEX_READ.as_raw()),
                L::GENERAL,
            ),
            Access::VertexShaderReadStorage => (S::VERTEX_SHADER, A::SHADER_STORAGE_READ, L::GENERAL),
            Access::FragmentShaderReadStorage => (S::FRAGMENT_SHADER, A::SHADER_STORAGE_READ, L::GENERAL),
            Access::GraphicsShaderReadStorage => {
                (S::from_raw(S::VERTEX_SHADER.as_raw() | S::FRAGMENT_SHADER.as_raw()), A::SHADER_STORAGE_READ, L::GENERAL)
            }
            Access::ColorAttachmentWrite => (S::COLOR_ATTACHMENT_OUTPUT, A::COLOR_ATTACHMENT_WRITE, L::COLOR_ATTACHMENT_OPTIMAL),
            Access::ColorAttachmentReadWrite => (
                S::COLOR_ATTACHMENT_OUTPUT,
                A::from_raw(A::COLOR_ATTACHMENT_READ.as_raw() | A::COLOR_ATTACHMENT_WRITE.as_raw()),
                L::COLOR_ATTACHMENT_OPTIMAL,
            ),
            // DEPTH_STENCIL_ATTACHMENT_OPTIMAL, not DEPTH_ATTACHMENT_OPTIMAL: the latter needs the
            // separateDepthStencilLayouts feature, and for a depth-only format the two are the same.
            Access::DepthAttachmentReadWrite => (
                S::from_raw(S::EARLY_FRAGMENT_TESTS.as_raw() | S::LATE_FRAGMENT_TESTS.as_raw()),
                A::from_raw(A::DEPTH_STENCIL_ATTACHMENT_READ.as_raw() | A::DEPTH_STENCIL_ATTACHMENT_WRITE.as_raw()),
                L::DEPTH_STENCIL_ATTACHMENT_OPTIMAL,
            ),
            Access::FragmentShaderSampledRead => (S::FRAGMENT_SHADER, A::SHADER_SAMPLED_READ, L::SHADER_READ_ONLY_OPTIMAL),
            Access::ComputeShaderRead => {
                (S::COMPUTE_SHADER, A::from_raw(A::SHADER_STORAGE_READ.as_raw() | A::UNIFORM_READ.as_raw()), L::GENERAL)
            }
            Access::ComputeShaderWrite => (S::COMPUTE_SHADER, A::SHADER_STORAGE_WRITE, L::GENERAL),
            Access::ComputeShaderReadWrite => {
                (S::COMPUTE_SHADER, A::from_raw(A::SHADER_STORAGE_READ.as_raw() | A::SHADER_STORAGE_WRITE.as_raw()), L::GENERAL)
            }
            Access::TransferRead => (S::COPY, A::TRANSFER_READ, L::TRANSFER_SRC_OPTIMAL),
            Access::TransferWrite => (S::COPY, A::TRANSFER_WRITE, L::TRANSFER_DST_OPTIMAL),
            Access::ClearGeneral => (S::CLEAR, A::TRANSFER_WRITE, L::GENERAL),
            Access::HostRead => (S::HOST, A::HOST_READ, L::GENERAL),
        };
        AccessInfo { stages, access, layout }
    }

    /// Whether the access writes memory.
    pub const fn writes(self) -> bool {
        let write = A::from_raw(
            A::SHADER_STORAGE_WRITE.as_raw()
                | A::COLOR_ATTACHMENT_WRITE.as_raw()
                | A::DEPTH_STENCIL_ATTACHMENT_WRITE.as_raw()
                | A::TRANSFER_WRITE.as_raw()
                | A::HOST_WRITE.as_raw(),
        );
        self.info().access.intersects(write)
    }
}

/// One resource a pass uses, and how.
#[derive(Clone, Copy)]
pub struct Use<'a> {
    pub resource: Resource<'a>,
    pub access: Access,
}

#[derive(Clone, Copy)]
pub enum Resource<'a> {
    Image(&'a Image),
    Buffer(&'a Buffer),
}

impl<'a> Use<'a> {
    pub fn image(image: &'a Image, access: Access) -> Self {
        Use { resource: Resource::Image(image), access }
    }

    pub fn buffer(buffer: &'a Buffer, access: Access) -> Self {
        Use { resource: Resource::Buffer(buffer), access }
    }
}

/// The last access of every image and buffer used so far in one command buffer. Everything starts
/// at [`Access::Nothing`]: each frame waits for the previous one's fence, so nothing from an earlier
/// submission is still running, and host writes made before vkQueueSubmit are visible to it.
#[derive(Default)]
pub struct Tracker {
    images: HashMap<vk::Image, Access>,
    buffers: HashMap<vk::Buffer, Access>,
}

impl Tracker {
    /// Records the barriers `uses` need after what came before, in one vkCmdPipelineBarrier2, and
    /// remembers `uses` as each resource's last access. `pass` names the pass in the log.
    pub fn transition(&mut self, device: &Device, cmd: vk::CommandBuffer, pass: &str, uses: &[Use]) {
        let mut images = Vec::new();
        let mut memory = vk::MemoryBarrier2::default();
        for u in uses {
            match u.resource {
                Resource::Image(image) => {
                    let before = self.images.insert(image.raw, u.access).unwrap_or(Access::Nothing);
                    if let Some((src, dst)) = dependency(before, u.access, true) {
                        log::trace!("barrier before {pass}: {} {before:?} → {:?}", image.name, u.access);
                        images.push(
                            vk::ImageMemoryBarrier2::default()
                                .src_stage_mask(src.stages)
                                .src_access_mask(src.access)
                                .old_layout(src.layout)
                                .dst_stage_mask(dst.stages)
                                .dst_access_mask(dst.access)
                                .new_layout(dst.layout)
                                .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
                                .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
                                .image(image.raw)
                                .subresource_range(full_range(image.aspect())),
                        );
                    }
                }
                Resource::Buffer(buffer) => {
                    let before = self.buffers.insert(buffer.raw, u.access).unwrap_or(Access::Nothing);
                    if let Some((src, dst)) = dependency(before, u.access, false) {
                        log::trace!("barrier before {pass}: {} {before:?} → {:?}", buffer.name, u.access);
                        // Buffers have no layout: one global memory barrier covers them all.
                        memory.src_stage_mask |= src.stages;
                        memory.src_access_mask |= src.access;
                        memory.dst_stage_mask |= dst.stages;
                        memory.dst_access_mask |= dst.access;
                    }
                }
            }
        }
        let memory = [memory];
        let global: &[vk::MemoryBarrier2] = if memory[0].dst_stage_mask.is_empty() { &[] } else { &memory };
        if images.is_empty() && global.is_empty() {
            return;
        }
        let dependency = vk::DependencyInfo::default().memory_barriers(global).image_memory_barriers(&images);
        // SAFETY: `cmd` is recording outside a rendering instance; the images and buffers are live
        // until the command buffer's fence signals.
        unsafe { device.raw.cmd_pipeline_barrier2(cmd, &dependency) };
    }
}

/// The (source, destination) of the barrier between two accesses of one resource, if one is
/// needed. The source access keeps only writes: reads need no availability operation.
fn dependency(before: Access, after: Access, image: bool) -> Option<(AccessInfo, AccessInfo)> {
    let (b, a) = (before.info(), after.info());
    let relayout = image && b.layout != a.layout;
    if before == Access::Nothing && !relayout {
        return None;
    }
    if !before.writes() && !after.writes() && !relayout {
        return None;
    }
    let src = AccessInfo { stages: b.stages, access: if before.writes() { b.access } else { A::NONE }, layout: b.layout };
    Some((src, a))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_after_reads_need_no_barrier_and_writes_always_do() {
        assert!(dependency(Access::ComputeShaderRead, Access::ComputeShaderRead, false).is_none());
        assert!(dependency(Access::Nothing, Access::ComputeShaderRead, false).is_none());
        let (src, dst) = dependency(Access::ComputeShaderWrite, Access::ComputeShaderRead, false).unwrap();
        assert_eq!((src.access, dst.access), (A::SHADER_STORAGE_WRITE, Access::ComputeShaderRead.info().access));
        // Write after read: an execution dependency, no memory to make available.
        let (src, _) = dependency(Access::ComputeShaderRead, Access::ComputeShaderWrite, false).unwrap();
        assert_eq!((src.stages, src.access), (S::COMPUTE_SHADER, A::NONE));
        // A mesh copied in, then drawn: vertex input waits for the copy and sees its writes.
        let (src, dst) = dependency(Access::TransferWrite, Access::VertexInput, false).unwrap();
        assert_eq!((src.stages, src.access), (S::COPY, A::TRANSFER_WRITE));
        assert!(dst.access.contains(A::VERTEX_ATTRIBUTE_READ | A::INDEX_READ));
    }

    #[test]
    fn a_layout_change_is_a_barrier_even_between_reads_and_a_load_sees_the_write() {
        let (src, dst) = dependency(Access::ComputeShaderRead, Access::TransferRead, true).unwrap();
        assert_eq!((src.layout, dst.layout), (L::GENERAL, L::TRANSFER_SRC_OPTIMAL));
        let (src, dst) = dependency(Access::Nothing, Access::ColorAttachmentWrite, true).unwrap();
        assert_eq!((src.layout, dst.layout), (L::UNDEFINED, L::COLOR_ATTACHMENT_OPTIMAL));
        // The lit image written by compute, then loaded by the raster pass: the barrier's destination
        // includes COLOR_ATTACHMENT_READ.
        let (_, dst) = dependency(Access::ComputeShaderWrite, Access::ColorAttachmentReadWrite, true).unwrap();
        assert!(dst.access.contains(A::COLOR_ATTACHMENT_READ | A::COLOR_ATTACHMENT_WRITE));
    }
}
