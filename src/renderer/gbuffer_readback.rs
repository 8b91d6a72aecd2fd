//! Reading the G-buffer back (tests, the CPU baseline): one host-visible buffer per image, decoded
//! to f32 on the host.

use super::Context;
use crate::camera::View;
use crate::error::Result;
use crate::gbuffer_layout::{decode_normal, decode_position, texel_bytes, GBufferLayout, PositionEncoding};
use crate::renderer::{EncodedGBuffer, FrameTargets, GBufferReadback};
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
        let buf = |bpp: u64, name: &str| {
            Buffer::new(&ctx.device, px * bpp, vk::BufferUsageFlags::TRANSFER_DST, MemoryLocation::GpuToCpu, name)
        };
        let (pb, nb) = texel_bytes(t.layout);
        Ok(GBufferBuffers {
            position: buf(pb, "gbuffer position readback")?,
            normal: buf(nb, "gbuffer normal readback")?,
            material: buf(4, "gbuffer material readback")?,
        })
    }

    /// Decodes to f32; depth-only positions are rebuilt on the pixel-centre rays of `view` in f64.
    pub(crate) fn decode(self, layout: GBufferLayout, view: &View) -> Result<GBufferReadback> {
        let n = (view.width * view.height) as usize;
        let (pb, nb) = texel_bytes(layout);
        let pos: Vec<u8> = self.position.read(n * pb as usize)?;
        let nor: Vec<u8> = self.normal.read(n * nb as usize)?;
        Ok(GBufferReadback {
            position: pos
                .chunks_exact(pb as usize)
                .enumerate()
                .map(|(i, t)| {
                    let p = decode_position(layout, t);
                    if layout.position != PositionEncoding::Depth {
                        return p;
                    }
                    let (o, d) = view.pixel_ray(i as u32 % view.width, i as u32 / view.width);
                    let forward = view.camera_to_world.transform_vector3(glam::DVec3::NEG_Z).normalize();
                    // o + t·d has view depth p[0]: solve along the ray, relative to the eye.
                    let rel = o - view.eye();
                    let t = (p[0] as f64 - rel.dot(forward)) / d.dot(forward);
                    (rel + t * d).as_vec3().to_array()
                })
                .collect(),
            normal: nor.chunks_exact(nb as usize).map(|t| decode_normal(layout, t)).collect(),
            material: self.material.read(n)?,
            encoded: EncodedGBuffer { layout, position: pos, normal: nor },
        })
    }
}
