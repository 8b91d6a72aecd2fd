//! Readback: copies the lit image — and the G-buffer, when the caller asks — into host-visible
//! buffers, and after the frame's fence decodes them on the host.

use super::plan::FrameInputs;
use super::Pass;
use crate::camera::View;
use crate::error::Result;
use crate::gbuffer_layout::{decode_normal, decode_position, position_from_depth, texel_bytes, GBufferLayout, PositionEncoding};
use crate::gpu::CameraParams;
use crate::options::GBufferRead;
use crate::vulkan::commands::copy_image_to_buffer;
use crate::vulkan::{Access, Buffer, Device, Image, Use};
use ash::vk;

/// The G-buffer as the lighting pass saw it, decoded to f32 on the host.
pub struct GBufferReadback {
    /// Camera-relative positions.
    pub position: Vec<[f32; 3]>,
    pub normal: Vec<[f32; 3]>,
    /// Material words (see `gpu::interface::material_word`).
    pub material: Vec<u32>,
    /// Mesh primitive instances ([`Scene::meshes`](crate::Scene::meshes) order; `NO_GEOMETRY` where
    /// nothing is hit), when the frame read them back.
    pub mesh: Option<Vec<u32>>,
    /// Each pixel's tint (baseColorTexture.rgb × COLOR_0.rgb, which multiplies kd), in frames of
    /// scenes with material inputs; None where the material's factors are the whole story.
    pub tint: Option<Vec<[f32; 3]>>,
    /// The position and normal images as the GPU stored them (texels of `layout`, row-major).
    pub encoded: EncodedGBuffer,
}

/// The G-buffer's position and normal images, undecoded: what the lighting pass reads.
pub struct EncodedGBuffer {
    pub layout: GBufferLayout,
    pub position: Vec<u8>,
    pub normal: Vec<u8>,
}

pub struct ReadbackPass<'f> {
    f: &'f FrameInputs<'f>,
    /// (image, buffer) pairs: the lit image first, then the G-buffer's position, normal, material,
    /// then the mesh ids and the tint when the frame has them (at `mesh` and `tint`).
    copies: Vec<(&'f Image, &'f Buffer)>,
    mesh: Option<usize>,
    tint: Option<usize>,
}

impl<'f> ReadbackPass<'f> {
    pub fn new(f: &'f FrameInputs<'f>) -> Self {
        let t = f.targets;
        let mut copies = vec![(&t.output, &t.readback)];
        let (mut mesh, mut tint) = (None, None);
        if f.options.read_gbuffer != GBufferRead::Nothing && f.lighting.is_some() {
            let [p, n, m] = f.buffers.gbuffer_readback();
            copies.extend([(&t.position, p), (&t.normal, n), (&t.material, m)]);
            if let (GBufferRead::SurfacesAndMeshes, Some(ids)) = (f.options.read_gbuffer, &t.mesh) {
                mesh = Some(copies.len());
                copies.push((ids, f.buffers.mesh_id_readback()));
            }
            if let Some(material) = f.material_targets {
                tint = Some(copies.len());
                copies.push((&material.tint, f.buffers.tint_readback()));
            }
        }
        ReadbackPass { f, copies, mesh, tint }
    }

    /// What the host reads after the fence: the barrier that makes the copies visible to it.
    pub fn host_reads(&self) -> Vec<Use<'f>> {
        self.copies.iter().map(|(_, buffer)| Use::buffer(buffer, Access::HostRead)).collect()
    }

    /// The lit image (linear RGBA, row-major, top row first) and the G-buffer if it was copied;
    /// after the frame's fence has signalled.
    pub fn read(&self) -> Result<(Vec<[f32; 4]>, Option<GBufferReadback>)> {
        let view = self.f.view;
        let n = (view.width * view.height) as usize;
        let pixels = self.copies[0].1.read(n)?;
        let gbuffer = match self.copies.as_slice() {
            [_, (_, p), (_, nb), (_, m), ..] => {
                let mut g = decode(self.f.layout, view, p, nb, m)?;
                if let Some(i) = self.mesh {
                    g.mesh = Some(self.copies[i].1.read(n)?);
                }
                if let Some(i) = self.tint {
                    // RGBA16F texels, as half-float bit patterns.
                    let texels: Vec<[u16; 4]> = self.copies[i].1.read(n)?;
                    g.tint = Some(texels.iter().map(|t| [0, 1, 2].map(|c| half::f16::from_bits(t[c]).to_f32())).collect());
                }
                Some(g)
            }
            _ => None,
        };
        Ok((pixels, gbuffer))
    }
}

impl Pass for ReadbackPass<'_> {
    fn timestamp(&self) -> Option<&'static str> {
        Some("readback")
    }

    fn uses(&self) -> Vec<Use<'_>> {
        // Whatever wrote the images last (compute, or the raster pass's attachments) must finish
        // before the copies read them, in the layout copies read from.
        let images = self.copies.iter().map(|(image, _)| Use::image(image, Access::TransferRead));
        images.chain(self.copies.iter().map(|(_, buffer)| Use::buffer(buffer, Access::TransferWrite))).collect()
    }

    fn record(&self, device: &Device, cmd: vk::CommandBuffer) {
        for (image, buffer) in &self.copies {
            copy_image_to_buffer(device, cmd, image, buffer);
        }
    }
}

/// Decodes to f32, as the lighting pass decodes (depth-only positions rebuilt on the pixel rays).
fn decode(layout: GBufferLayout, view: &View, position: &Buffer, normal: &Buffer, material: &Buffer) -> Result<GBufferReadback> {
    let n = (view.width * view.height) as usize;
    let (pb, nb) = texel_bytes(layout);
    let camera = CameraParams::new(view);
    let pos: Vec<u8> = position.read(n * pb as usize)?;
    let nor: Vec<u8> = normal.read(n * nb as usize)?;
    Ok(GBufferReadback {
        position: pos
            .chunks_exact(pb as usize)
            .enumerate()
            .map(|(i, t)| {
                let p = decode_position(layout, t);
                if layout.position != PositionEncoding::Depth {
                    return p;
                }
                position_from_depth(&camera, [view.width, view.height], i as u32 % view.width, i as u32 / view.width, p[0])
            })
            .collect(),
        normal: nor.chunks_exact(nb as usize).map(|t| decode_normal(layout, t)).collect(),
        material: material.read(n)?,
        mesh: None,
        tint: None,
        encoded: EncodedGBuffer { layout, position: pos, normal: nor },
    })
}
