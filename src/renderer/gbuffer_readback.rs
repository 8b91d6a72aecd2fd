//! Reading the G-buffer back (tests, the CPU baseline): one host-visible buffer per image, decoded
//! to f32 on the host.

use super::Context;
use crate::error::Result;
use crate::gbuffer_layout::{decode_normal, decode_position, texel_bytes, GBufferLayout};
use crate::renderer::{FrameTargets, GBufferReadback};
use crate::vulkan::{Buffer, MemoryLocation};
use ash::vk;

pub(crate) struct GBufferBuffers {
    pub(crate) position: Buffer,
    pub(crate) normal: Buffer,
    pub(crate) material: Buffer,
}

impl GBufferBuffers {
    pub(crate) fn new(ctx: &Context, t: &FrameTargets) -> Result<Self> {
        let px = t.extent.width as u64 * t.extent.height as u64;
        let buf = |bpp: u64, name: &str| Buffer::new(&ctx.device, px * bpp, vk::BufferUsageFlags::TRANSFER_DST, MemoryLocation::GpuToCpu, name);
        let (pb, nb) = texel_bytes(t.layout);
        Ok(GBufferBuffers { position: buf(pb, "gbuffer position readback")?, normal: buf(nb, "gbuffer normal readback")?, material: buf(4, "gbuffer material readback")? })
    }

    pub(crate) fn decode(self, layout: GBufferLayout, n: usize) -> Result<GBufferReadback> {
        let (pb, nb) = texel_bytes(layout);
        let pos: Vec<u8> = self.position.read(n * pb as usize)?;
        let nor: Vec<u8> = self.normal.read(n * nb as usize)?;
        Ok(GBufferReadback {
            position: pos.chunks_exact(pb as usize).map(|t| decode_position(layout, t)).collect(),
            normal: nor.chunks_exact(nb as usize).map(|t| decode_normal(layout, t)).collect(),
            material: self.material.read(n)?,
        })
    }
}
