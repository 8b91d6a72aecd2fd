//! The buffers a frame fills and the next frame fills again: the lights, the tile light lists, the
//! Gouraud and flat colours, the G-buffer read-back. The context keeps one set, and a frame that
//! needs more than any frame before replaces only the buffer that is too small (frames of one
//! batch, alike in size, stop allocating after the first).

use crate::error::Result;
use crate::vulkan::{Buffer, BufferRange, Device, MemoryLocation};
use ash::vk;
use std::sync::Arc;

/// One buffer kept between frames and replaced by a larger one when a frame needs more.
struct Grown {
    buffer: Option<Buffer>,
    /// The bytes this frame uses (≤ the buffer's size).
    used: vk::DeviceSize,
    usage: vk::BufferUsageFlags,
    location: MemoryLocation,
    name: &'static str,
}

impl Grown {
    fn new(usage: vk::BufferUsageFlags, location: MemoryLocation, name: &'static str) -> Self {
        Grown { buffer: None, used: 0, usage, location, name }
    }

    fn ensure(&mut self, device: &Arc<Device>, bytes: vk::DeviceSize) -> Result<()> {
        // Vulkan has no empty buffers: a buffer the frame does not read still gets a few bytes.
        let bytes = bytes.max(16);
        if self.buffer.as_ref().is_none_or(|b| b.size < bytes) {
            // The old buffer is no longer in use: the frame that used it has completed.
            self.buffer = None;
            self.buffer = Some(Buffer::new(device, bytes, self.usage, self.location, self.name)?);
        }
        self.used = bytes;
        Ok(())
    }

    fn get(&self) -> BufferRange<'_> {
        let buffer = self.buffer.as_ref().expect("FrameBuffers::prepare sized every buffer before the passes read them");
        buffer.range(self.used)
    }
}

/// How many bytes of each buffer a frame needs.
#[derive(Clone, Copy, Debug, Default)]
pub struct FrameBufferSizes {
    pub lights: vk::DeviceSize,
    pub tile_lists: vk::DeviceSize,
    pub vertex_colors: vk::DeviceSize,
    pub triangle_colors: vk::DeviceSize,
    /// The G-buffer read-back: (position, normal, material, mesh id, tint) bytes, when the frame
    /// reads it back (mesh ids 0 unless it reads them too; tint 0 unless the frame has one).
    pub gbuffer_readback: Option<[vk::DeviceSize; 5]>,
}

pub struct FrameBuffers {
    /// Camera-relative lights, rewritten by the host every frame and read once by the GPU:
    /// host-visible memory, no staging copy.
    lights: Grown,
    /// Written by the tile culling pass, read by the lighting pass: GPU-only.
    tile_lists: Grown,
    /// Per vertex (Gouraud) and per triangle (flat): written by the surface lighting pass, read by
    /// the colour raster pass. GPU-only.
    vertex_colors: Grown,
    triangle_colors: Grown,
    /// The G-buffer's images copied for the host: host-visible, cached where the device offers it.
    gbuffer_readback: [Grown; 5],
}

impl Default for FrameBuffers {
    fn default() -> Self {
        use vk::BufferUsageFlags as U;
        let gpu = |name| Grown::new(U::STORAGE_BUFFER, MemoryLocation::GpuOnly, name);
        let readback = |name| Grown::new(U::TRANSFER_DST, MemoryLocation::GpuToCpu, name);
        FrameBuffers {
            // The lighting pass reads the first lights again as a uniform buffer (its unrolled loop).
            lights: Grown::new(U::STORAGE_BUFFER | U::UNIFORM_BUFFER, MemoryLocation::CpuToGpu, "frame lights"),
            tile_lists: gpu("tile light lists"),
            vertex_colors: gpu("vertex colours"),
            triangle_colors: gpu("triangle colours"),
            gbuffer_readback: [
                readback("gbuffer position readback"),
                readback("gbuffer normal readback"),
                readback("gbuffer material readback"),
                readback("gbuffer mesh id readback"),
                readback("gbuffer tint readback"),
            ],
        }
    }
}

impl FrameBuffers {
    /// Makes every buffer at least as large as this frame needs.
    pub fn prepare(&mut self, device: &Arc<Device>, sizes: &FrameBufferSizes) -> Result<()> {
        self.lights.ensure(device, sizes.lights)?;
        self.tile_lists.ensure(device, sizes.tile_lists)?;
        self.vertex_colors.ensure(device, sizes.vertex_colors)?;
        self.triangle_colors.ensure(device, sizes.triangle_colors)?;
        if let Some(bytes) = sizes.gbuffer_readback {
            for (buffer, bytes) in self.gbuffer_readback.iter_mut().zip(bytes).filter(|(_, bytes)| *bytes > 0) {
                buffer.ensure(device, bytes)?;
            }
        }
        Ok(())
    }

    pub fn lights(&self) -> &Buffer {
        self.lights.get().buffer
    }

    /// The lights, for the host to write before the submission.
    pub fn lights_mut(&mut self) -> &mut Buffer {
        self.lights.buffer.as_mut().expect("FrameBuffers::prepare sized every buffer before the passes read them")
    }

    /// The tile lists, bound as exactly the bytes this frame's tiles use (the culling pass reads the
    /// bound length).
    pub fn tile_lists(&self) -> BufferRange<'_> {
        self.tile_lists.get()
    }

    pub fn vertex_colors(&self) -> BufferRange<'_> {
        self.vertex_colors.get()
    }

    pub fn triangle_colors(&self) -> BufferRange<'_> {
        self.triangle_colors.get()
    }

    /// The (position, normal, material) read-back buffers; prepared only for frames that read the
    /// G-buffer back.
    pub fn gbuffer_readback(&self) -> [&Buffer; 3] {
        let [p, n, m, ..] = &self.gbuffer_readback;
        [p, n, m].map(|g| g.get().buffer)
    }

    /// The mesh id read-back buffer; prepared only for frames that read mesh ids back.
    pub fn mesh_id_readback(&self) -> &Buffer {
        self.gbuffer_readback[3].get().buffer
    }

    /// The tint read-back buffer; prepared only for textured frames that read the G-buffer back.
    pub fn tint_readback(&self) -> &Buffer {
        self.gbuffer_readback[4].get().buffer
    }
}
