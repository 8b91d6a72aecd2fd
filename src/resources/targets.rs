//! The images of one frame size: G-buffer (position, normal, material word, depth, and mesh ids
//! for frames that read them back), the lit HDR image, and the host-visible readback buffer.

use crate::error::Result;
use crate::gbuffer_layout::{GBufferLayout, DEPTH_FORMAT, MATERIAL_FORMAT};
use crate::renderer::Context;
use crate::vulkan::{Buffer, Image, MemoryLocation};
use ash::vk;

pub const OUTPUT_FORMAT: vk::Format = vk::Format::R32G32B32A32_SFLOAT;

pub struct FrameTargets {
    pub extent: vk::Extent2D,
    pub layout: GBufferLayout,
    pub position: Image,
    pub normal: Image,
    pub material: Image,
    pub depth: Image,
    /// Each pixel's mesh primitive instance (the mesh AOV): only in targets made
    /// [`with_mesh_ids`](Self::with_mesh_ids), so other frames neither allocate nor write it.
    pub mesh: Option<Image>,
    pub output: Image,
    pub readback: Buffer,
}

impl FrameTargets {
    pub fn new(ctx: &Context, width: u32, height: u32, layout: GBufferLayout) -> Result<Self> {
        let d = &ctx.device;
        let extent = vk::Extent2D { width, height };
        use vk::ImageUsageFlags as U;
        // G-buffer images are colour attachments for the raster pass, storage images for the compute
        // pass, and transfer sources for tests that read the G-buffer back.
        let gbuf = U::COLOR_ATTACHMENT | U::STORAGE | U::TRANSFER_SRC;
        Ok(FrameTargets {
            extent,
            layout,
            position: Image::new_2d(d, extent, layout.position_format(), gbuf, "gbuffer position")?,
            normal: Image::new_2d(d, extent, layout.normal_format(), gbuf, "gbuffer normal")?,
            material: Image::new_2d(d, extent, MATERIAL_FORMAT, gbuf, "gbuffer material")?,
            depth: Image::new_2d(d, extent, DEPTH_FORMAT, U::DEPTH_STENCIL_ATTACHMENT, "gbuffer depth")?,
            mesh: None,
            // TRANSFER_DST: pixels outside the lighting pass's rectangle are cleared to the background.
            output: Image::new_2d(
                d,
                extent,
                OUTPUT_FORMAT,
                U::STORAGE | U::COLOR_ATTACHMENT | U::TRANSFER_SRC | U::TRANSFER_DST,
                "lit image",
            )?,
            readback: Buffer::new(
                d,
                width as u64 * height as u64 * 16,
                vk::BufferUsageFlags::TRANSFER_DST,
                MemoryLocation::GpuToCpu,
                "readback",
            )?,
        })
    }

    /// These targets with the mesh id image that frames reading mesh ids back write.
    pub fn with_mesh_ids(mut self, ctx: &Context) -> Result<Self> {
        use vk::ImageUsageFlags as U;
        let usage = U::COLOR_ATTACHMENT | U::TRANSFER_SRC;
        self.mesh = Some(Image::new_2d(&ctx.device, self.extent, MATERIAL_FORMAT, usage, "gbuffer mesh ids")?);
        Ok(self)
    }
}
