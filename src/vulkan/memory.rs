//! Buffers, images and their memory. One allocation per resource: illume creates tens of resources,
//! far below maxMemoryAllocationCount (≥ 4096), so a sub-allocator would be machinery without need.

use super::device::Device;
use crate::error::{Error, Result};
use ash::vk;
use std::sync::Arc;

/// Where a resource's memory should live, which decides the memory type.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MemoryLocation {
    /// DEVICE_LOCAL: read and written only by the GPU.
    GpuOnly,
    /// HOST_VISIBLE | HOST_COHERENT: written by the CPU every frame (lights, staging).
    CpuToGpu,
    /// HOST_VISIBLE | HOST_COHERENT, HOST_CACHED preferred: read back by the CPU (cached reads are fast).
    GpuToCpu,
}

fn find_memory_type(device: &Device, type_bits: u32, location: MemoryLocation) -> Result<u32> {
    use vk::MemoryPropertyFlags as F;
    let (required, preferred) = match location {
        MemoryLocation::GpuOnly => (F::DEVICE_LOCAL, F::empty()),
        MemoryLocation::CpuToGpu => (F::HOST_VISIBLE | F::HOST_COHERENT, F::DEVICE_LOCAL),
        MemoryLocation::GpuToCpu => (F::HOST_VISIBLE | F::HOST_COHERENT, F::HOST_CACHED),
    };
    let props = &device.memory_properties;
    let candidates = (0..props.memory_type_count)
        .filter(|&i| type_bits & (1 << i) != 0 && props.memory_types[i as usize].property_flags.contains(required));
    candidates
        .max_by_key(|&i| (props.memory_types[i as usize].property_flags.contains(preferred), std::cmp::Reverse(i)))
        .ok_or_else(|| Error::Vulkan(format!("no memory type for {location:?} (type bits {type_bits:#b})")))
}

fn allocate(device: &Device, req: vk::MemoryRequirements, location: MemoryLocation, name: &str) -> Result<vk::DeviceMemory> {
    let info = vk::MemoryAllocateInfo::default().allocation_size(req.size).memory_type_index(find_memory_type(
        device,
        req.memory_type_bits,
        location,
    )?);
    // SAFETY: a valid allocate-info for this device.
    let memory = unsafe { device.raw.allocate_memory(&info, None) }
        .map_err(|e| Error::Vulkan(format!("allocating {} bytes for {name}: {e:?}", req.size)))?;
    device.name(memory, &format!("{name} memory"));
    Ok(memory)
}

pub struct Buffer {
    device: Arc<Device>,
    pub raw: vk::Buffer,
    memory: vk::DeviceMemory,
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
        let info = vk::BufferCreateInfo::default().size(size).usage(usage).sharing_mode(vk::SharingMode::EXCLUSIVE);
        // SAFETY: valid create-info; the buffer is destroyed in Drop.
        let raw = unsafe { device.raw.create_buffer(&info, None) }?;
        device.name(raw, name);
        // SAFETY: `raw` is a live buffer of this device.
        let req = unsafe { device.raw.get_buffer_memory_requirements(raw) };
        let memory = allocate(device, req, location, name)?;
        // SAFETY: memory was allocated against this buffer's requirements, offset 0 is aligned.
        unsafe { device.raw.bind_buffer_memory(raw, memory, 0) }?;
        let mapped = match location {
            MemoryLocation::GpuOnly => None,
            // SAFETY: host-visible memory, mapped once for the buffer's lifetime and unmapped by vkFreeMemory.
            _ => Some(unsafe { device.raw.map_memory(memory, 0, vk::WHOLE_SIZE, vk::MemoryMapFlags::empty()) }? as *mut u8),
        };
        Ok(Buffer { device: device.clone(), raw, memory, size, mapped, name: name.to_string() })
    }

    /// Copies `data` to the start of a host-visible buffer (coherent memory: no flush needed).
    pub fn write<T: bytemuck::Pod>(&self, data: &[T]) -> Result<()> {
        let bytes: &[u8] = bytemuck::cast_slice(data);
        let ptr = self.mapped.ok_or_else(|| Error::Vulkan("write to a buffer that is not host-visible".into()))?;
        if bytes.len() as u64 > self.size {
            return Err(Error::Vulkan(format!("write of {} bytes to a {}-byte buffer", bytes.len(), self.size)));
        }
        // SAFETY: `ptr` maps `size` bytes and the GPU is not using the range (callers write before submit).
        unsafe { std::ptr::copy_nonoverlapping(bytes.as_ptr(), ptr, bytes.len()) };
        Ok(())
    }

    /// Reads `len` elements of T from a host-visible buffer after the GPU finished writing it.
    pub fn read<T: bytemuck::Pod>(&self, len: usize) -> Result<Vec<T>> {
        let ptr = self.mapped.ok_or_else(|| Error::Vulkan("read from a buffer that is not host-visible".into()))?;
        let bytes = len * std::mem::size_of::<T>();
        if bytes as u64 > self.size {
            return Err(Error::Vulkan(format!("read of {bytes} bytes from a {}-byte buffer", self.size)));
        }
        let mut out = vec![T::zeroed(); len];
        // SAFETY: coherent mapping, GPU work finished (fence waited, host-read barrier recorded).
        unsafe { std::ptr::copy_nonoverlapping(ptr, out.as_mut_ptr() as *mut u8, bytes) };
        Ok(out)
    }
}

/// A buffer's first `bytes` bytes (vk::WHOLE_SIZE: all of it), as a descriptor binds them.
#[derive(Clone, Copy)]
pub struct BufferRange<'a> {
    pub buffer: &'a Buffer,
    pub bytes: vk::DeviceSize,
}

impl<'a> From<&'a Buffer> for BufferRange<'a> {
    fn from(buffer: &'a Buffer) -> Self {
        BufferRange { buffer, bytes: vk::WHOLE_SIZE }
    }
}

impl Buffer {
    pub fn range(&self, bytes: vk::DeviceSize) -> BufferRange<'_> {
        BufferRange { buffer: self, bytes }
    }
}

impl Drop for Buffer {
    fn drop(&mut self) {
        // SAFETY: the owner guarantees the GPU no longer uses the buffer (frames wait on their fence).
        unsafe {
            self.device.raw.destroy_buffer(self.raw, None);
            self.device.raw.free_memory(self.memory, None);
        }
    }
}

pub struct Image {
    device: Arc<Device>,
    pub raw: vk::Image,
    pub view: vk::ImageView,
    memory: vk::DeviceMemory,
    pub format: vk::Format,
    pub extent: vk::Extent2D,
    /// The debug name, also used in error and log messages.
    pub name: String,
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
        let info = vk::ImageCreateInfo::default()
            .image_type(vk::ImageType::TYPE_2D)
            .format(format)
            .extent(vk::Extent3D { width: extent.width, height: extent.height, depth: 1 })
            .mip_levels(1)
            .array_layers(1)
            .samples(vk::SampleCountFlags::TYPE_1)
            .tiling(vk::ImageTiling::OPTIMAL)
            .usage(usage)
            .sharing_mode(vk::SharingMode::EXCLUSIVE)
            .initial_layout(vk::ImageLayout::UNDEFINED);
        // SAFETY: valid create-info; destroyed in Drop.
        let raw = unsafe { device.raw.create_image(&info, None) }
            .map_err(|e| Error::Vulkan(format!("creating {name} ({}×{} {format:?}): {e:?}", extent.width, extent.height)))?;
        device.name(raw, name);
        // SAFETY: live image of this device.
        let req = unsafe { device.raw.get_image_memory_requirements(raw) };
        let memory = allocate(device, req, MemoryLocation::GpuOnly, name)?;
        // SAFETY: memory allocated for this image's requirements.
        unsafe { device.raw.bind_image_memory(raw, memory, 0) }?;
        let aspect = aspect_of(format);
        let view_info = vk::ImageViewCreateInfo::default()
            .image(raw)
            .view_type(vk::ImageViewType::TYPE_2D)
            .format(format)
            .subresource_range(full_range(aspect));
        // SAFETY: the image is live and bound to memory.
        let view = unsafe { device.raw.create_image_view(&view_info, None) }?;
        device.name(view, &format!("{name} view"));
        Ok(Image { device: device.clone(), raw, view, memory, format, extent, name: name.to_string() })
    }

    pub fn aspect(&self) -> vk::ImageAspectFlags {
        aspect_of(self.format)
    }
}

pub fn aspect_of(format: vk::Format) -> vk::ImageAspectFlags {
    match format {
        vk::Format::D32_SFLOAT | vk::Format::D16_UNORM => vk::ImageAspectFlags::DEPTH,
        _ => vk::ImageAspectFlags::COLOR,
    }
}

pub fn full_range(aspect: vk::ImageAspectFlags) -> vk::ImageSubresourceRange {
    vk::ImageSubresourceRange { aspect_mask: aspect, base_mip_level: 0, level_count: 1, base_array_layer: 0, layer_count: 1 }
}

impl Drop for Image {
    fn drop(&mut self) {
        // SAFETY: the GPU no longer uses the image; the view goes before the image, memory last.
        unsafe {
            self.device.raw.destroy_image_view(self.view, None);
            self.device.raw.destroy_image(self.raw, None);
            self.device.raw.free_memory(self.memory, None);
        }
    }
}

// SAFETY: the mapped pointer is only dereferenced through &self methods that copy whole ranges, and
// Vulkan handles are plain integers; synchronising GPU access is the renderer's job (fences).
unsafe impl Send for Buffer {}
unsafe impl Sync for Buffer {}
