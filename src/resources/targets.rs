//! The images of one frame size: G-buffer (position, normal, material word, depth, and mesh ids
//! for frames that read them back), the lit HDR image, and the host-visible readback buffer.

use crate::error::{Error, Result, Shortage};
use crate::gbuffer_layout::{GBufferLayout, MATERIAL_FORMAT};
use crate::options::{check_size, SideLimit, MAX_SIDE};
use crate::passes::needs;
use crate::renderer::Context;
use crate::vulkan::capabilities::format_bytes;
use crate::vulkan::{Buffer, Device, Image, MemoryLocation};
use ash::vk;
use std::sync::Arc;

pub const OUTPUT_FORMAT: vk::Format = vk::Format::R32G32B32A32_SFLOAT;

pub struct FrameTargets {
    pub extent: vk::Extent2D,
    /// The layout the caller asked for.
    pub requested: GBufferLayout,
    /// The layout the images have: `requested`, or its fallback on this device (passes/needs.rs).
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
    pub fn new(ctx: &Context, width: u32, height: u32, requested: GBufferLayout) -> Result<Self> {
        let d = &ctx.device;
        d.alive()?;
        // The device's limit first: where both refuse a size, the device's is the one to name.
        check_size(width, height, SideLimit::Device(d.capabilities.limits.max_image_dimension2_d))?;
        check_size(width, height, MAX_SIDE)?;
        let layout = needs::gbuffer_layout(&d.capabilities, requested)?;
        let depth_format = ctx.choices.depth_format;
        let extent = vk::Extent2D { width, height };
        let images = [
            ("gbuffer position", layout.position_format()),
            ("gbuffer normal", layout.normal_format()),
            ("gbuffer material", MATERIAL_FORMAT),
            ("gbuffer depth", depth_format),
            ("lit image", OUTPUT_FORMAT),
        ];
        // Sizes first: a frame too large for the device fails here, naming the image, before
        // anything is allocated (the allocations check again, with the driver's exact sizes).
        for (name, format) in images {
            check_fits(d, name, width as u64 * height as u64 * format_bytes(format))?;
        }
        check_fits(d, "readback", width as u64 * height as u64 * 16)?;
        use vk::ImageUsageFlags as U;
        // G-buffer images are colour attachments for the raster pass, storage images for the compute
        // pass, and transfer sources for tests that read the G-buffer back.
        let gbuf = U::COLOR_ATTACHMENT | U::STORAGE | U::TRANSFER_SRC;
        Ok(FrameTargets {
            extent,
            requested,
            layout,
            position: Image::new_2d(d, extent, layout.position_format(), gbuf, images[0].0)?,
            normal: Image::new_2d(d, extent, layout.normal_format(), gbuf, images[1].0)?,
            material: Image::new_2d(d, extent, MATERIAL_FORMAT, gbuf, images[2].0)?,
            depth: Image::new_2d(d, extent, depth_format, U::DEPTH_STENCIL_ATTACHMENT, images[3].0)?,
            mesh: None,
            // TRANSFER_DST: pixels outside the lighting pass's rectangle are cleared to the background.
            output: Image::new_2d(
                d,
                extent,
                OUTPUT_FORMAT,
                U::STORAGE | U::COLOR_ATTACHMENT | U::TRANSFER_SRC | U::TRANSFER_DST,
                images[4].0,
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

    /// The device the images were made on.
    pub fn device(&self) -> &Arc<Device> {
        self.output.device()
    }
}

/// Whether `bytes` for `what` can be one allocation on this device at all.
fn check_fits(device: &Device, what: &str, bytes: u64) -> Result<()> {
    let max = device.capabilities.max_memory_allocation_size;
    if bytes > max {
        return Err(Error::OutOfMemory { what: what.to_string(), bytes, heap: None, shortage: Shortage::AllocationLimit(max) });
    }
    Ok(())
}

/// The G-buffer's material inputs, for scenes with textures or vertex colours: per pixel, what
/// multiplies kd (the base colour texture × COLOR_0: the "tint") and what multiplies ke (the
/// emissive texture: the "glow"). Untextured frames neither allocate nor write them; the context
/// keeps one pair per frame size (FrameResources).
pub struct MaterialTargets {
    pub tint: Image,
    pub glow: Image,
}

/// RGBA16F: 11 bits of mantissa keep an 8-bit sRGB texel's linear value to better than 1/255 after
/// encoding, where RGBA8 would band in the darks.
pub const MATERIAL_INPUT_FORMAT: vk::Format = vk::Format::R16G16B16A16_SFLOAT;

impl MaterialTargets {
    pub fn new(device: &Arc<Device>, extent: vk::Extent2D) -> Result<Self> {
        use vk::ImageUsageFlags as U;
        // TRANSFER_SRC: the tint is read back with the G-buffer (the albedo AOV of textured scenes).
        // SAMPLED: the lighting pass reads them with texelFetch (glsl/lighting.comp).
        let usage = U::COLOR_ATTACHMENT | U::SAMPLED | U::TRANSFER_SRC;
        for name in ["gbuffer tint", "gbuffer glow"] {
            check_fits(device, name, extent.width as u64 * extent.height as u64 * format_bytes(MATERIAL_INPUT_FORMAT))?;
        }
        Ok(MaterialTargets {
            tint: Image::new_2d(device, extent, MATERIAL_INPUT_FORMAT, usage, "gbuffer tint")?,
            glow: Image::new_2d(device, extent, MATERIAL_INPUT_FORMAT, usage, "gbuffer glow")?,
        })
    }
}

/// The blend layer's format: RGBA16F, which every device can blend into (COLOR_ATTACHMENT_BLEND is
/// mandatory for it, not for the lit image's RGBA32F) and use as a storage image.
pub const BLEND_LAYER_FORMAT: vk::Format = vk::Format::R16G16B16A16_SFLOAT;

/// The image the alpha-blended meshes are blended into on a device whose lit image format cannot
/// blend (passes/raster_color.rs `BlendTarget::Layer`), made for the frames that need it only.
pub fn blend_layer(device: &Arc<Device>, extent: vk::Extent2D) -> Result<Image> {
    use vk::ImageUsageFlags as U;
    check_fits(device, "blend layer", extent.width as u64 * extent.height as u64 * format_bytes(BLEND_LAYER_FORMAT))?;
    // Blended into as a colour attachment, read by the composite as a storage image.
    Image::new_2d(device, extent, BLEND_LAYER_FORMAT, U::COLOR_ATTACHMENT | U::STORAGE, "blend layer")
}
