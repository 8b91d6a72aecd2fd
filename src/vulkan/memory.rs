//! Buffers, images and their memory. One allocation per resource: illume creates tens of resources,
//! far below maxMemoryAllocationCount (≥ 4096), so a sub-allocator would be machinery without need.
//!
//! Memory is chosen by what the resource is for ([`MemoryLocation`]), each choice said below, with
//! every candidate memory type tried in order of preference: a full heap (the 256 MiB BAR window of
//! a discrete GPU without resizable BAR, say) falls back to the next type. Sizes are checked against
//! maxMemoryAllocationSize, maxBufferSize and the heap before allocating, so that a too-large image
//! is a one-line error naming it, not a driver's bare VK_ERROR_OUT_OF_DEVICE_MEMORY.
//!
//! Every wrapper is built field by field from null handles, so that an error at any step drops a
//! half-made wrapper whose Drop destroys what was made (vkDestroy* and vkFreeMemory accept null).

use super::capabilities::{format_bytes, FormatUse, Need};
use super::device::Device;
use super::faults::Call;
use crate::error::{Error, Heap, Result, Shortage};
use ash::vk;
use std::sync::atomic::Ordering;
use std::sync::Arc;

/// What a resource's memory is for, which decides the memory type.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MemoryLocation {
    /// Read and written only by the GPU (scene buffers, images, tile lists): DEVICE_LOCAL, and not
    /// HOST_VISIBLE where the device has the choice, to leave the host-visible window to the
    /// resources below that need it.
    GpuOnly,
    /// Upload staging, written once by the host and copied once by the GPU: HOST_VISIBLE, and not
    /// DEVICE_LOCAL where possible. On a discrete GPU without resizable BAR, device-local
    /// host-visible memory is a 256 MiB window; a scene's staging would fill it (and fail) while
    /// system memory is what a copy reads from anyway.
    Staging,
    /// Small buffers the host rewrites every frame and the GPU reads in place (the lights):
    /// HOST_VISIBLE, DEVICE_LOCAL preferred (BAR memory: the GPU reads it at device-memory speed, the
    /// host writes through a write-combined mapping), host memory where there is none or it is full.
    CpuToGpu,
    /// Read back by the host (the lit image, the G-buffer): HOST_VISIBLE, HOST_CACHED preferred,
    /// because the host reads every byte and uncached reads are several times slower. Cached memory
    /// need not be coherent: then the host invalidates its cache before reading ([`Buffer::read`]).
    GpuToCpu,
}

impl MemoryLocation {
    /// The flags a memory type must have, and the preferences among those that have them, most
    /// important first: (flag, wanted).
    fn rule(self) -> (vk::MemoryPropertyFlags, &'static [(vk::MemoryPropertyFlags, bool)]) {
        use vk::MemoryPropertyFlags as F;
        match self {
            MemoryLocation::GpuOnly => (F::DEVICE_LOCAL, &[(F::HOST_VISIBLE, false)]),
            MemoryLocation::Staging => (F::HOST_VISIBLE, &[(F::DEVICE_LOCAL, false), (F::HOST_COHERENT, true)]),
            MemoryLocation::CpuToGpu => (F::HOST_VISIBLE, &[(F::DEVICE_LOCAL, true), (F::HOST_COHERENT, true)]),
            MemoryLocation::GpuToCpu => (F::HOST_VISIBLE, &[(F::HOST_CACHED, true), (F::HOST_COHERENT, true)]),
        }
    }
}

/// The memory types of `props` that `type_bits` allows for `location`, best first. `type_bits` is a
/// resource's memoryTypeBits, which name the real device's types: `backing[i]` is the real type
/// behind `props`' type i (they differ under a device profile with memory types of its own).
fn candidates(props: &vk::PhysicalDeviceMemoryProperties, backing: &[u32], type_bits: u32, location: MemoryLocation) -> Vec<u32> {
    let (required, preferences) = location.rule();
    let flags = |i: u32| props.memory_types[i as usize].property_flags;
    let allowed = |i: u32| backing.get(i as usize).is_some_and(|&real| type_bits & (1 << real) != 0);
    let mut types: Vec<u32> = (0..props.memory_type_count).filter(|&i| allowed(i) && flags(i).contains(required)).collect();
    // A stable sort: among equals, the driver's order (which the spec asks to be best first).
    types.sort_by_key(|&i| preferences.iter().map(|&(flag, wanted)| flags(i).contains(flag) != wanted).collect::<Vec<_>>());
    types
}

fn heap_of(props: &vk::PhysicalDeviceMemoryProperties, memory_type: u32) -> Heap {
    let index = props.memory_types[memory_type as usize].heap_index;
    let heap = props.memory_heaps[index as usize];
    Heap { index, bytes: heap.size, device_local: heap.flags.contains(vk::MemoryHeapFlags::DEVICE_LOCAL) }
}

/// An allocation, freed on drop.
struct Memory {
    device: Arc<Device>,
    raw: vk::DeviceMemory,
    size: u64,
    flags: vk::MemoryPropertyFlags,
}

impl Drop for Memory {
    fn drop(&mut self) {
        if self.device.hung() {
            return;
        }
        // SAFETY: the resource bound to it is destroyed first (field order of its owner); freeing
        // also unmaps it.
        unsafe { self.device.raw.free_memory(self.raw, None) };
        self.device.live.allocations.fetch_sub(1, Ordering::Relaxed);
    }
}

/// Allocates memory for `req` by `location`'s rule, checking the limits first.
fn allocate(device: &Arc<Device>, req: vk::MemoryRequirements, location: MemoryLocation, what: &str) -> Result<Memory> {
    let caps = &device.capabilities;
    if req.size > caps.max_memory_allocation_size {
        let shortage = Shortage::AllocationLimit(caps.max_memory_allocation_size);
        return Err(Error::OutOfMemory { what: what.to_string(), bytes: req.size, heap: None, shortage });
    }
    // VUID-vkAllocateMemory-maxMemoryAllocationCount-04101: at most this many allocations alive.
    let live = device.live.allocations.load(Ordering::Relaxed);
    if live >= caps.limits.max_memory_allocation_count {
        return Err(Error::Unsupported(format!(
            "{what} needs memory allocation {}; {} allows {} at once (maxMemoryAllocationCount, \
             VUID-vkAllocateMemory-maxMemoryAllocationCount-04101)",
            live + 1,
            caps.name,
            caps.limits.max_memory_allocation_count
        )));
    }
    let types = candidates(&caps.memory, &caps.memory_type_backing, req.memory_type_bits, location);
    if types.is_empty() {
        return Err(Error::Unsupported(format!(
            "{what} needs {location:?} memory, and {} has no memory type for it (type bits {:#b})",
            caps.name, req.memory_type_bits
        )));
    }
    let (memory_type, raw) = first_that_fits(&caps.memory, &types, req.size, what, |memory_type| {
        // A device profile's memory type is backed by one of the real device's.
        let real_type = caps.memory_type_backing[memory_type as usize];
        let info = vk::MemoryAllocateInfo::default().allocation_size(req.size).memory_type_index(real_type);
        match device.faults.injected("vkAllocateMemory", Call::Allocate) {
            Some(injected) => Err(injected),
            // SAFETY: a valid allocate-info for this device; freed by Memory's Drop.
            None => unsafe { device.raw.allocate_memory(&info, None) },
        }
    })
    .map_err(|e| match e {
        Failure::OutOfMemory(e) => e,
        Failure::Driver(r) => device.error("vkAllocateMemory", r),
    })?;
    device.live.allocations.fetch_add(1, Ordering::Relaxed);
    device.name(raw, &format!("{what} memory"));
    let flags = caps.memory.memory_types[memory_type as usize].property_flags;
    if Some(&memory_type) != types.first() {
        log::info!("{what}: memory type {memory_type} ({flags:?}) after the preferred ones had no room");
    }
    Ok(Memory { device: device.clone(), raw, size: req.size, flags })
}

/// Why no memory type gave an allocation.
enum Failure {
    /// Every candidate was too small or full: the error names the need and the (last) heap.
    OutOfMemory(Error),
    /// Another failure of the driver's, which trying other types would not mend.
    Driver(vk::Result),
}

/// Allocates `bytes` with `try_type` from the first of `types` (best first) whose heap can hold it
/// and has room now: a full heap (the 256 MiB BAR window of a discrete GPU without resizable BAR,
/// say) falls back to the next type, in another heap or the same.
fn first_that_fits<T>(
    props: &vk::PhysicalDeviceMemoryProperties,
    types: &[u32],
    bytes: u64,
    what: &str,
    mut try_type: impl FnMut(u32) -> Result<T, vk::Result>,
) -> Result<(u32, T), Failure> {
    let out_of_memory =
        |heap, shortage| Failure::OutOfMemory(Error::OutOfMemory { what: what.to_string(), bytes, heap, shortage });
    let mut failure = out_of_memory(types.first().map(|&t| heap_of(props, t)), Shortage::HeapSize);
    for &memory_type in types {
        let heap = heap_of(props, memory_type);
        if bytes > heap.bytes {
            continue;
        }
        match try_type(memory_type) {
            Ok(made) => return Ok((memory_type, made)),
            Err(r @ (vk::Result::ERROR_OUT_OF_DEVICE_MEMORY | vk::Result::ERROR_OUT_OF_HOST_MEMORY)) => {
                failure = out_of_memory(Some(heap), Shortage::Exhausted(r));
            }
            Err(r) => return Err(Failure::Driver(r)),
        }
    }
    Err(failure)
}

pub struct Buffer {
    // Field order is drop order: the buffer before its memory.
    device: Arc<Device>,
    pub raw: vk::Buffer,
    memory: Option<Memory>,
    pub size: vk::DeviceSize,
    /// Persistently mapped pointer for host-visible buffers.
    mapped: Option<*mut u8>,
    /// The debug name, also used in error and log messages.
    pub name: String,
}

impl Buffer {
    pub fn new(
        device: &Arc<Device>,
        size: u64,
        usage: vk::BufferUsageFlags,
        location: MemoryLocation,
        name: &str,
    ) -> Result<Self> {
        // Vulkan forbids zero-sized buffers; an empty light list still gets a (never read) buffer.
        let size = size.max(16);
        let max = device.capabilities.max_buffer_size;
        if size > max {
            return Err(Error::OutOfMemory {
                what: name.to_string(),
                bytes: size,
                heap: None,
                shortage: Shortage::BufferLimit(max),
            });
        }
        let mut buffer =
            Buffer { device: device.clone(), raw: vk::Buffer::null(), memory: None, size, mapped: None, name: name.to_string() };
        let info = vk::BufferCreateInfo::default().size(size).usage(usage).sharing_mode(vk::SharingMode::EXCLUSIVE);
        // SAFETY: valid create-info; the buffer is destroyed in Drop.
        buffer.raw = device.create("vkCreateBuffer", || unsafe { device.raw.create_buffer(&info, None) })?;
        device.name(buffer.raw, name);
        // SAFETY: `raw` is a live buffer of this device.
        let req = unsafe { device.raw.get_buffer_memory_requirements(buffer.raw) };
        let memory = buffer.memory.insert(allocate(device, req, location, name)?);
        // SAFETY: memory was allocated against this buffer's requirements, offset 0 is aligned.
        device.vk("vkBindBufferMemory", unsafe { device.raw.bind_buffer_memory(buffer.raw, memory.raw, 0) })?;
        if location != MemoryLocation::GpuOnly {
            // SAFETY: host-visible memory, mapped once for the buffer's lifetime and unmapped by vkFreeMemory.
            let ptr = device.vk("vkMapMemory", unsafe {
                device.raw.map_memory(memory.raw, 0, vk::WHOLE_SIZE, vk::MemoryMapFlags::empty())
            })?;
            buffer.mapped = Some(ptr as *mut u8);
        }
        Ok(buffer)
    }

    /// The device the buffer was made on.
    pub fn device(&self) -> &Arc<Device> {
        &self.device
    }

    /// The mapped range of `bytes` bytes from `offset` as a flush or invalidate covers it: offsets
    /// and sizes in whole nonCoherentAtomSize units, or to the end of the allocation.
    fn mapped_range(&self, offset: u64, bytes: u64) -> Option<vk::MappedMemoryRange<'static>> {
        let memory = self.memory.as_ref()?;
        if memory.flags.contains(vk::MemoryPropertyFlags::HOST_COHERENT) {
            return None;
        }
        let atom = self.device.capabilities.limits.non_coherent_atom_size.max(1);
        let start = offset / atom * atom;
        let end = (offset + bytes).div_ceil(atom) * atom;
        let size = if end >= memory.size { vk::WHOLE_SIZE } else { end - start };
        Some(vk::MappedMemoryRange::default().memory(memory.raw).offset(start).size(size))
    }

    /// Copies `data` to the start of a host-visible buffer, before the submission that reads it.
    /// `&mut self`: nothing else may write the mapping meanwhile.
    pub fn write<T: bytemuck::Pod>(&mut self, data: &[T]) -> Result<()> {
        self.write_at(0, bytemuck::cast_slice(data))
    }

    /// Copies `bytes` into a host-visible buffer from byte `offset` on, before the submission that
    /// reads them: what a staging buffer reused for several copies is filled with.
    pub fn write_at(&mut self, offset: u64, bytes: &[u8]) -> Result<()> {
        let ptr = self.mapped.ok_or_else(|| Error::Internal(format!("write to {}, which is not host-visible", self.name)))?;
        if offset.checked_add(bytes.len() as u64).is_none_or(|end| end > self.size) {
            return Err(Error::Internal(format!(
                "write of {} bytes at {offset} to {}, a {}-byte buffer",
                bytes.len(),
                self.name,
                self.size
            )));
        }
        // SAFETY: `ptr` maps `size` bytes, of which `offset..offset + len` lie inside (checked above),
        // and the GPU is not using the range (callers write before the submit that reads it, or after
        // the fence of the one that read it before).
        unsafe { std::ptr::copy_nonoverlapping(bytes.as_ptr(), ptr.add(offset as usize), bytes.len()) };
        // Memory that is not HOST_COHERENT keeps host writes in the host's caches until they are
        // flushed; vkQueueSubmit then makes flushed writes visible to the device.
        if let Some(range) = self.mapped_range(offset, bytes.len() as u64) {
            // SAFETY: the range lies in this buffer's mapped allocation, aligned as the spec asks.
            self.device.vk("vkFlushMappedMemoryRanges", unsafe { self.device.raw.flush_mapped_memory_ranges(&[range]) })?;
            self.device.host_cache_operations.flushes.fetch_add(1, Ordering::Relaxed);
        }
        Ok(())
    }

    /// Reads `len` elements of T from a host-visible buffer after the GPU finished writing it.
    pub fn read<T: bytemuck::Pod>(&self, len: usize) -> Result<Vec<T>> {
        let ptr = self.mapped.ok_or_else(|| Error::Internal(format!("read from {}, which is not host-visible", self.name)))?;
        let bytes = len * std::mem::size_of::<T>();
        if bytes as u64 > self.size {
            return Err(Error::Internal(format!("read of {bytes} bytes from {}, a {}-byte buffer", self.name, self.size)));
        }
        // The GPU's writes reached memory (the fence, and the barrier to HOST_READ); memory that is
        // not HOST_COHERENT may still hold stale lines of it in the host's caches: invalidate them.
        if let Some(range) = self.mapped_range(0, bytes as u64) {
            // SAFETY: as in `write`; no host write to the range is pending.
            self.device
                .vk("vkInvalidateMappedMemoryRanges", unsafe { self.device.raw.invalidate_mapped_memory_ranges(&[range]) })?;
            self.device.host_cache_operations.invalidations.fetch_add(1, Ordering::Relaxed);
        }
        let mut out = vec![T::zeroed(); len];
        // SAFETY: the mapping holds `size` ≥ `bytes` bytes; GPU work finished (fence waited, host-read barrier recorded).
        unsafe { std::ptr::copy_nonoverlapping(ptr, out.as_mut_ptr() as *mut u8, bytes) };
        Ok(out)
    }
}

/// A range of a buffer as a descriptor binds it: `bytes` bytes from `offset` (vk::WHOLE_SIZE:
/// to the end).
#[derive(Clone, Copy)]
pub struct BufferRange<'a> {
    pub buffer: &'a Buffer,
    pub offset: vk::DeviceSize,
    pub bytes: vk::DeviceSize,
}

impl<'a> From<&'a Buffer> for BufferRange<'a> {
    fn from(buffer: &'a Buffer) -> Self {
        BufferRange { buffer, offset: 0, bytes: vk::WHOLE_SIZE }
    }
}

impl Buffer {
    /// The first `bytes` bytes.
    pub fn range(&self, bytes: vk::DeviceSize) -> BufferRange<'_> {
        BufferRange { buffer: self, offset: 0, bytes }
    }

    /// `bytes` bytes from `offset`.
    pub fn window(&self, offset: vk::DeviceSize, bytes: vk::DeviceSize) -> BufferRange<'_> {
        BufferRange { buffer: self, offset, bytes }
    }
}

impl BufferRange<'_> {
    /// The bytes the range covers.
    pub fn len(&self) -> vk::DeviceSize {
        if self.bytes == vk::WHOLE_SIZE {
            self.buffer.size - self.offset
        } else {
            self.bytes
        }
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

impl Drop for Buffer {
    fn drop(&mut self) {
        if self.device.hung() {
            return;
        }
        // SAFETY: the owner guarantees the GPU no longer uses the buffer (frames wait on their
        // fence); the memory (a later field) is freed after it.
        unsafe { self.device.raw.destroy_buffer(self.raw, None) };
    }
}

pub struct Image {
    // Field order is drop order: view and image (in Drop), then the memory.
    device: Arc<Device>,
    pub raw: vk::Image,
    pub view: vk::ImageView,
    memory: Option<Memory>,
    pub format: vk::Format,
    pub extent: vk::Extent2D,
    /// Mip levels (1 for every image but textures).
    pub mip_levels: u32,
    /// The debug name, also used in error and log messages.
    pub name: String,
}

/// The format uses an image's usage flags need.
fn format_uses(usage: vk::ImageUsageFlags) -> Vec<FormatUse> {
    use vk::ImageUsageFlags as U;
    [
        (U::STORAGE, FormatUse::StorageImage),
        (U::COLOR_ATTACHMENT, FormatUse::ColorAttachment),
        (U::DEPTH_STENCIL_ATTACHMENT, FormatUse::DepthAttachment),
        (U::TRANSFER_SRC, FormatUse::TransferSrc),
        (U::TRANSFER_DST, FormatUse::TransferDst),
        (U::SAMPLED, FormatUse::SampledImage),
    ]
    .into_iter()
    .filter(|(flag, _)| usage.contains(*flag))
    .map(|(_, u)| u)
    .collect()
}

impl Image {
    /// A 2D, single-mip, optimally tiled image in device-local memory, with a view of the whole image.
    pub fn new_2d(
        device: &Arc<Device>,
        extent: vk::Extent2D,
        format: vk::Format,
        usage: vk::ImageUsageFlags,
        name: &str,
    ) -> Result<Self> {
        Self::with_mips(device, extent, format, usage, 1, name)
    }

    /// As [`Image::new_2d`], with `mip_levels` levels (a texture's mip chain), all in the view.
    pub fn with_mips(
        device: &Arc<Device>,
        extent: vk::Extent2D,
        format: vk::Format,
        usage: vk::ImageUsageFlags,
        mip_levels: u32,
        name: &str,
    ) -> Result<Self> {
        super::valid_usage::image_extent(&device.capabilities, name, extent, usage)?;
        // The passes choose their formats from the capabilities; this is the backstop.
        for u in format_uses(usage) {
            device.capabilities.require(name, &[Need::Format(format, u.alone())])?;
        }
        let mut image = Image {
            device: device.clone(),
            raw: vk::Image::null(),
            view: vk::ImageView::null(),
            memory: None,
            format,
            extent,
            mip_levels,
            name: name.to_string(),
        };
        let info = vk::ImageCreateInfo::default()
            .image_type(vk::ImageType::TYPE_2D)
            .format(format)
            .extent(vk::Extent3D { width: extent.width, height: extent.height, depth: 1 })
            .mip_levels(mip_levels)
            .array_layers(1)
            .samples(vk::SampleCountFlags::TYPE_1)
            .tiling(vk::ImageTiling::OPTIMAL)
            .usage(usage)
            .sharing_mode(vk::SharingMode::EXCLUSIVE)
            .initial_layout(vk::ImageLayout::UNDEFINED);
        // SAFETY: valid create-info; destroyed in Drop.
        image.raw = device.create("vkCreateImage", || unsafe { device.raw.create_image(&info, None) }).map_err(|e| match e {
            Error::Vk { result: r @ (vk::Result::ERROR_OUT_OF_DEVICE_MEMORY | vk::Result::ERROR_OUT_OF_HOST_MEMORY), .. } => {
                Error::OutOfMemory {
                    what: name.to_string(),
                    bytes: extent.width as u64 * extent.height as u64 * format_bytes(format),
                    heap: None,
                    shortage: Shortage::Exhausted(r),
                }
            }
            e => e,
        })?;
        device.name(image.raw, name);
        // SAFETY: live image of this device.
        let req = unsafe { device.raw.get_image_memory_requirements(image.raw) };
        let memory = image.memory.insert(allocate(device, req, MemoryLocation::GpuOnly, name)?);
        // SAFETY: memory allocated for this image's requirements.
        device.vk("vkBindImageMemory", unsafe { device.raw.bind_image_memory(image.raw, memory.raw, 0) })?;
        let view_info = vk::ImageViewCreateInfo::default()
            .image(image.raw)
            .view_type(vk::ImageViewType::TYPE_2D)
            .format(format)
            .subresource_range(full_range(aspect_of(format)));
        // SAFETY: the image is live and bound to memory.
        image.view = device.create("vkCreateImageView", || unsafe { device.raw.create_image_view(&view_info, None) })?;
        device.name(image.view, &format!("{name} view"));
        Ok(image)
    }

    pub fn aspect(&self) -> vk::ImageAspectFlags {
        aspect_of(self.format)
    }

    /// The device the image was made on.
    pub fn device(&self) -> &Arc<Device> {
        &self.device
    }
}

pub fn aspect_of(format: vk::Format) -> vk::ImageAspectFlags {
    match format {
        vk::Format::D32_SFLOAT | vk::Format::D16_UNORM | vk::Format::X8_D24_UNORM_PACK32 => vk::ImageAspectFlags::DEPTH,
        // A combined format's barriers and views name both aspects (without
        // separateDepthStencilLayouts the two move together).
        vk::Format::D24_UNORM_S8_UINT | vk::Format::D32_SFLOAT_S8_UINT | vk::Format::D16_UNORM_S8_UINT => {
            vk::ImageAspectFlags::DEPTH | vk::ImageAspectFlags::STENCIL
        }
        _ => vk::ImageAspectFlags::COLOR,
    }
}

/// Every mip level and the one layer: what views and barriers of illume's images cover.
pub fn full_range(aspect: vk::ImageAspectFlags) -> vk::ImageSubresourceRange {
    vk::ImageSubresourceRange {
        aspect_mask: aspect,
        base_mip_level: 0,
        level_count: vk::REMAINING_MIP_LEVELS,
        base_array_layer: 0,
        layer_count: 1,
    }
}

impl Drop for Image {
    fn drop(&mut self) {
        if self.device.hung() {
            return;
        }
        // SAFETY: the GPU no longer uses the image; the view goes before the image, the memory (a
        // later field) after both. Null handles (a half-made image) are ignored.
        unsafe {
            self.device.raw.destroy_image_view(self.view, None);
            self.device.raw.destroy_image(self.raw, None);
        }
    }
}

// SAFETY: the mapped pointer is written only through `&mut self` and read through `&self` (whole
// ranges copied out), so shared references never race on it; Vulkan handles are plain integers;
// synchronising GPU access is the renderer's job (fences).
unsafe impl Send for Buffer {}
unsafe impl Sync for Buffer {}

#[cfg(test)]
mod tests {
    use super::*;
    use vk::MemoryPropertyFlags as F;

    const MIB: u64 = 1 << 20;

    /// A discrete GPU without resizable BAR: 8 GiB of VRAM, 16 GiB of system memory, and the
    /// 256 MiB BAR window (device-local and host-visible), in the order such drivers list them.
    fn discrete() -> vk::PhysicalDeviceMemoryProperties {
        let mut p = vk::PhysicalDeviceMemoryProperties { memory_type_count: 4, memory_heap_count: 3, ..Default::default() };
        p.memory_heaps[0] = vk::MemoryHeap { size: 8192 * MIB, flags: vk::MemoryHeapFlags::DEVICE_LOCAL };
        p.memory_heaps[1] = vk::MemoryHeap { size: 16384 * MIB, flags: vk::MemoryHeapFlags::empty() };
        p.memory_heaps[2] = vk::MemoryHeap { size: 256 * MIB, flags: vk::MemoryHeapFlags::DEVICE_LOCAL };
        let types = [
            (F::DEVICE_LOCAL, 0),
            (F::HOST_VISIBLE | F::HOST_COHERENT, 1),
            (F::HOST_VISIBLE | F::HOST_COHERENT | F::HOST_CACHED, 1),
            (F::DEVICE_LOCAL | F::HOST_VISIBLE | F::HOST_COHERENT, 2),
        ];
        for (i, (property_flags, heap_index)) in types.into_iter().enumerate() {
            p.memory_types[i] = vk::MemoryType { property_flags, heap_index };
        }
        p
    }

    #[test]
    fn each_intent_ranks_the_memory_types_of_a_discrete_gpu() {
        let p = discrete();
        // Staging stays out of the BAR window (last resort); readback prefers cached memory; the
        // per-frame buffers prefer the BAR window; GPU-only resources never take host-visible VRAM
        // first.
        assert_eq!(candidates(&p, &[0, 1, 2, 3], 0b1111, MemoryLocation::Staging), [1, 2, 3]);
        assert_eq!(candidates(&p, &[0, 1, 2, 3], 0b1111, MemoryLocation::GpuToCpu), [2, 1, 3]);
        assert_eq!(candidates(&p, &[0, 1, 2, 3], 0b1111, MemoryLocation::CpuToGpu), [3, 1, 2]);
        assert_eq!(candidates(&p, &[0, 1, 2, 3], 0b1111, MemoryLocation::GpuOnly), [0, 3]);
        // Only the types the resource allows.
        assert_eq!(candidates(&p, &[0, 1, 2, 3], 0b1001, MemoryLocation::Staging), [3]);
        assert!(candidates(&p, &[0, 1, 2, 3], 0b0001, MemoryLocation::Staging).is_empty());
    }

    #[test]
    fn a_full_or_too_small_heap_falls_back_to_the_next_type() {
        let p = discrete();
        let order = candidates(&p, &[0, 1, 2, 3], 0b1111, MemoryLocation::CpuToGpu);
        // The BAR window is full: the lights go to system memory.
        let mut tried = Vec::new();
        let full_bar = |t: u32| {
            tried.push(t);
            if t == 3 {
                Err(vk::Result::ERROR_OUT_OF_DEVICE_MEMORY)
            } else {
                Ok(())
            }
        };
        let Ok((chosen, ())) = first_that_fits(&p, &order, MIB, "frame lights", full_bar) else { panic!("no fallback") };
        assert_eq!((chosen, tried), (1, vec![3, 1]));
        // 300 MiB cannot be in the 256 MiB window at all: not even tried there.
        let mut tried = Vec::new();
        let Ok((chosen, ())) = first_that_fits(&p, &order, 300 * MIB, "big", |t| {
            tried.push(t);
            Ok(())
        }) else {
            panic!("no fallback")
        };
        assert_eq!((chosen, tried), (1, vec![1]));
        // Every heap full: the error names the need and the last heap tried, one line.
        let Err(Failure::OutOfMemory(e)) =
            first_that_fits(&p, &order, MIB, "frame lights", |_| Err::<(), _>(vk::Result::ERROR_OUT_OF_HOST_MEMORY))
        else {
            panic!("not an out-of-memory error")
        };
        assert_eq!(
            e.to_string(),
            "out of memory: frame lights needs 1.0 MiB, and heap 1 (host, 16.0 GiB) has no room for it (ERROR_OUT_OF_HOST_MEMORY)"
        );
        // Any other failure stops the search.
        let mut tried = 0;
        let lost = first_that_fits(&p, &order, MIB, "x", |_| {
            tried += 1;
            Err::<(), _>(vk::Result::ERROR_DEVICE_LOST)
        });
        assert!(matches!(lost, Err(Failure::Driver(vk::Result::ERROR_DEVICE_LOST))) && tried == 1);
    }
}
