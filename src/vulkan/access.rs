//! Barriers from declared accesses (in the spirit of Tobias Hector's simple_vulkan_synchronization
//! and kajiya's vk_sync): a pass says how it uses each image and buffer — an [`Access`] — and
//! [`Tracker`] turns each resource's history (its last write and every read since) and next access
//! into the pipeline barrier between them. One table ([`Access::info`]) maps an access to its
//! pipeline stages, memory access flags and image layout; nothing else in illume types those three
//! by hand, and no "from" side is ever written: the tracker remembers it.
//!
//! The rules a barrier follows (Vulkan spec, "Synchronization and Cache Control"):
//! - a read waits for the last write and sees its memory (an execution dependency plus making the
//!   write available and visible) — unless an earlier read since that write, in the same stages
//!   with the same access, already did: read-after-write;
//! - a write waits for every read since the last write (an execution dependency on all their
//!   stages, nothing to make available: the reads' own barriers did that for the write before
//!   them), or for the last write itself, with its memory, where nothing read it:
//!   write-after-read and write-after-write;
//! - a layout transition is itself a write, so it needs the same, and what follows it waits for it.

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
                let reads = A::SHADER_STORAGE_READ.as_raw() | A::UNIFORM_READ.as_raw() | A::SHADER_SAMPLED_READ.as_raw();
                (S::COMPUTE_SHADER, A::from_raw(reads), L::GENERAL)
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

/// A resource's accesses that the next one may have to wait for: the last write, and the reads
/// since it. Made of stage and access masks rather than [`Access`] values, because a layout
/// transition is a write with no access of its own.
#[derive(Clone, Debug, PartialEq, Eq)]
struct History {
    /// The stages of the last write (NONE: nothing written yet in this command buffer). For a
    /// layout transition, the stages of the access it was made for: the barrier's second scope,
    /// which a later barrier's first scope chains to.
    write_stages: vk::PipelineStageFlags2,
    /// The last write's memory accesses, still to be made available (NONE after a layout
    /// transition: its writes are made available by the barrier itself).
    write_access: vk::AccessFlags2,
    /// Every read since the last write (deduplicated): what a write must wait for, and, as
    /// (stages, access) pairs, what a barrier has already made the write visible to.
    reads: Vec<AccessInfo>,
    /// The image's layout (that of its last access; UNDEFINED at first; ignored for buffers).
    layout: vk::ImageLayout,
}

impl Default for History {
    fn default() -> Self {
        History { write_stages: S::NONE, write_access: A::NONE, reads: Vec::new(), layout: L::UNDEFINED }
    }
}

impl History {
    /// The barrier `next` needs after this history (source with the old layout, destination with
    /// the new), if any, and the history after it.
    fn then(&self, next: Access, image: bool) -> (Option<(AccessInfo, AccessInfo)>, History) {
        let n = next.info();
        let relayout = image && self.layout != n.layout;
        if next.writes() || relayout {
            // Write-after-read waits for every reader (execution only); write-after-write, with no
            // read between, waits for the writer and makes its memory available.
            let src = if self.reads.is_empty() {
                AccessInfo { stages: self.write_stages, access: self.write_access, layout: self.layout }
            } else {
                let stages = self.reads.iter().fold(S::NONE, |s, r| s | r.stages);
                AccessInfo { stages, access: A::NONE, layout: self.layout }
            };
            let after = if next.writes() {
                History { write_stages: n.stages, write_access: n.access, reads: Vec::new(), layout: n.layout }
            } else {
                // A transition for a read: the read is the first since this "write", and already
                // sees it (the barrier made it visible to exactly this read).
                History { write_stages: n.stages, write_access: A::NONE, reads: vec![n], layout: n.layout }
            };
            // Nothing before and no layout to change (a buffer's first write): nothing to wait for.
            let barrier = (!src.stages.is_empty() || relayout).then_some((src, n));
            return (barrier, after);
        }
        // A read in the current layout: it waits for the last write, unless nothing was written or
        // a barrier since made the write visible to these stages for this access already.
        let seen = self.reads.iter().any(|r| r.stages.contains(n.stages) && r.access.contains(n.access));
        let barrier = (!self.write_stages.is_empty() && !seen)
            .then_some((AccessInfo { stages: self.write_stages, access: self.write_access, layout: self.layout }, n));
        let mut after = self.clone();
        if !n.stages.is_empty() && !after.reads.contains(&n) {
            after.reads.push(n);
        }
        (barrier, after)
    }
}

/// Every image and buffer used so far in one command buffer, with its [`History`]. Everything
/// starts with none: each frame waits for the previous one's fence, so nothing from an earlier
/// submission is still running, and host writes made before vkQueueSubmit are visible to it.
#[derive(Default)]
pub struct Tracker {
    images: HashMap<vk::Image, History>,
    buffers: HashMap<vk::Buffer, History>,
}

impl Tracker {
    /// Records the barriers `uses` need after what came before, in one vkCmdPipelineBarrier2, and
    /// adds `uses` to each resource's history. `pass` names the pass in the log.
    pub fn transition(&mut self, device: &Device, cmd: vk::CommandBuffer, pass: &str, uses: &[Use]) {
        let mut images = Vec::new();
        let mut memory = vk::MemoryBarrier2::default();
        for u in uses {
            match u.resource {
                Resource::Image(image) => {
                    let history = self.images.entry(image.raw).or_default();
                    let (barrier, after) = history.then(u.access, true);
                    *history = after;
                    if let Some((src, dst)) = barrier {
                        log::trace!("barrier before {pass}: {} {src:?} → {:?}", image.name, u.access);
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
                    let history = self.buffers.entry(buffer.raw).or_default();
                    let (barrier, after) = history.then(u.access, false);
                    *history = after;
                    if let Some((src, dst)) = barrier {
                        log::trace!("barrier before {pass}: {} {src:?} → {:?}", buffer.name, u.access);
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

#[cfg(test)]
mod tests {
    use super::*;

    /// The barriers a sequence of accesses to one resource needs, in order (None: no barrier).
    fn barriers(accesses: &[Access], image: bool) -> Vec<Option<(AccessInfo, AccessInfo)>> {
        let mut history = History::default();
        accesses
            .iter()
            .map(|&a| {
                let (barrier, after) = history.then(a, image);
                history = after;
                barrier
            })
            .collect()
    }

    /// The barrier between `before` (the resource's only access so far) and `after`.
    fn dependency(before: Access, after: Access, image: bool) -> Option<(AccessInfo, AccessInfo)> {
        barriers(&[before, after], image)[1]
    }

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

    #[test]
    fn a_write_after_reads_in_two_stages_waits_for_both() {
        use Access::*;
        let b = barriers(&[ComputeShaderWrite, VertexShaderReadStorage, FragmentShaderReadStorage, ComputeShaderWrite], false);
        // Each reader waits for the compute write and sees it.
        for read in &b[1..3] {
            let (src, _) = read.unwrap();
            assert_eq!((src.stages, src.access), (S::COMPUTE_SHADER, A::SHADER_STORAGE_WRITE));
        }
        assert_eq!(b[1].unwrap().1.stages, S::VERTEX_SHADER);
        assert_eq!(b[2].unwrap().1.stages, S::FRAGMENT_SHADER);
        // The second write waits for both readers (execution only), not just the last.
        let (src, dst) = b[3].unwrap();
        assert_eq!((src.stages, src.access), (S::VERTEX_SHADER | S::FRAGMENT_SHADER, A::NONE));
        assert_eq!(dst.stages, S::COMPUTE_SHADER);
    }

    #[test]
    fn a_read_waits_for_the_last_write_once_per_stage_and_access() {
        use Access::*;
        let b = barriers(&[TransferWrite, FragmentShaderReadStorage, VertexInput, FragmentShaderReadStorage], false);
        // The read in a new stage waits for the copy, not for the reader before it.
        let (src, dst) = b[2].unwrap();
        assert_eq!((src.stages, src.access), (S::COPY, A::TRANSFER_WRITE));
        assert!(dst.stages.contains(S::VERTEX_ATTRIBUTE_INPUT));
        // The fragment shader was already made to wait: no second barrier.
        assert!(b[3].is_none());
        // Both raster stages, then one of them: covered.
        let b = barriers(&[ComputeShaderWrite, GraphicsShaderReadStorage, VertexShaderReadStorage], false);
        assert!(b[2].is_none());
    }

    #[test]
    fn what_follows_a_layout_transition_waits_for_it() {
        use Access::*;
        // Written by compute, copied from (a transition for a read), then read by compute again in
        // GENERAL (a second transition, after the copy's read).
        let b = barriers(&[ComputeShaderWrite, TransferRead, ComputeShaderRead], true);
        let (src, dst) = b[1].unwrap();
        assert_eq!((src.stages, src.access, src.layout), (S::COMPUTE_SHADER, A::SHADER_STORAGE_WRITE, L::GENERAL));
        assert_eq!(dst.layout, L::TRANSFER_SRC_OPTIMAL);
        let (src, dst) = b[2].unwrap();
        assert_eq!((src.stages, src.access, src.layout), (S::COPY, A::NONE, L::TRANSFER_SRC_OPTIMAL));
        assert_eq!(dst.layout, L::GENERAL);
        // A transition for a compute read, then a read in another stage in the same layout: it
        // waits for the transition (chained through the compute stage it was made for).
        let b = barriers(&[ComputeShaderRead, FragmentShaderReadStorage], true);
        assert_eq!(b[0].unwrap().0.layout, L::UNDEFINED);
        let (src, dst) = b[1].unwrap();
        assert_eq!((src.stages, src.access, src.layout, dst.layout), (S::COMPUTE_SHADER, A::NONE, L::GENERAL, L::GENERAL));
    }
}
