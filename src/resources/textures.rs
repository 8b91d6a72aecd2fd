//! A scene's textures on the GPU: each [`Texture`] as a sampled image with its mip chain and a
//! sampler made from its glTF sampler, uploaded once, and the array the material-input shaders
//! bind (`textures[MAX_TEXTURES]`, the unused slots filled with one white texel).
//!
//! Mip levels are made on the host, each level a 2 × 2 box average of the one above in linear
//! light (sRGB texels decoded first, so that a checker averages to the grey it looks like from
//! afar), and copied with the base level in one transfer.

use crate::error::{Error, Result};
use crate::gpu::interface::MAX_TEXTURES;
use crate::renderer::Context;
use crate::scene::surface::{ColorSpace, Filter, Sampler as SamplerDesc, Wrap};
use crate::scene::Texture;
use crate::vulkan::memory::MemoryLocation;
use crate::vulkan::{Access, Buffer, Image, Sampler, Tracker, Use};
use ash::vk;
use std::collections::HashMap;

pub struct GpuTextures {
    /// The scene's textures, in `Scene::textures` order, then the white texel.
    images: Vec<Image>,
    /// One sampler per distinct glTF sampler.
    samplers: Vec<Sampler>,
    /// Each image's sampler (an index into `samplers`).
    sampler_of: Vec<usize>,
}

impl GpuTextures {
    pub fn new(ctx: &Context, textures: &[Texture]) -> Result<Self> {
        if textures.len() > MAX_TEXTURES as usize - 1 {
            return Err(Error::InvalidScene(format!(
                "the scene uses {} textures; illume binds at most {} (MAX_TEXTURES, one slot kept for 'no texture')",
                textures.len(),
                MAX_TEXTURES - 1
            )));
        }
        let device = &ctx.device;
        let white = Texture {
            name: "white texel".into(),
            width: 1,
            height: 1,
            pixels: vec![255; 4],
            color_space: ColorSpace::Linear,
            sampler: SamplerDesc { mipmap: None, ..SamplerDesc::default() },
        };
        let all: Vec<&Texture> = textures.iter().chain(std::iter::once(&white)).collect();
        let mut samplers = Vec::new();
        let mut known: HashMap<SamplerDesc, usize> = HashMap::new();
        let mut sampler_of = Vec::new();
        let mut images = Vec::new();
        let mut levels = Vec::new();
        for t in &all {
            let chain = mip_chain(t);
            let format = match t.color_space {
                // The hardware decodes sRGB texels before filtering, as the glTF spec asks.
                ColorSpace::Srgb => vk::Format::R8G8B8A8_SRGB,
                ColorSpace::Linear => vk::Format::R8G8B8A8_UNORM,
            };
            let extent = vk::Extent2D { width: t.width, height: t.height };
            let usage = vk::ImageUsageFlags::SAMPLED | vk::ImageUsageFlags::TRANSFER_DST;
            images.push(Image::with_mips(device, extent, format, usage, chain.len() as u32, &t.name)?);
            let next = samplers.len();
            let index = *known.entry(t.sampler).or_insert(next);
            if index == next {
                samplers.push(Sampler::new(device, &sampler_info(&t.sampler), &format!("sampler of {}", t.name))?);
            }
            sampler_of.push(index);
            levels.push(chain);
        }
        // One staging buffer holding every level of every texture.
        let mut bytes = Vec::new();
        let mut offsets = Vec::new();
        for chain in &levels {
            let mut mine = Vec::new();
            for level in chain {
                mine.push(bytes.len() as u64);
                bytes.extend_from_slice(level);
            }
            offsets.push(mine);
        }
        let mut staging = Buffer::new(
            device,
            bytes.len() as u64,
            vk::BufferUsageFlags::TRANSFER_SRC,
            MemoryLocation::Staging,
            "textures staging",
        )?;
        staging.write(&bytes)?;
        ctx.submit("upload textures", |cmd| {
            let mut tracker = Tracker::default();
            let writes: Vec<Use> = images.iter().map(|i| Use::image(i, Access::TransferWrite)).collect();
            tracker.transition(device, cmd, "texture upload", &writes);
            for (image, offsets) in images.iter().zip(&offsets) {
                crate::vulkan::commands::copy_buffer_to_mips(device, cmd, &staging, image, offsets);
            }
            // The layout the fragment shaders sample in. Frames do not list textures among their
            // passes' uses: nothing writes them again, and this submission completes (the submit
            // waits) before any frame samples them.
            let reads: Vec<Use> = images.iter().map(|i| Use::image(i, Access::FragmentShaderSampledRead)).collect();
            tracker.transition(device, cmd, "texture upload", &reads);
        })?;
        Ok(GpuTextures { images, samplers, sampler_of })
    }

    /// The texture array's descriptors: the scene's textures, then the white texel in every slot left.
    pub fn bindings(&self) -> Vec<(&Image, &Sampler)> {
        let white = self.images.len() - 1;
        (0..MAX_TEXTURES as usize)
            .map(|slot| {
                let i = slot.min(white);
                (&self.images[i], &self.samplers[self.sampler_of[i]])
            })
            .collect()
    }
}

/// glTF's sampler as Vulkan's. Without mipmaps the LOD is clamped to the base level.
fn sampler_info(s: &SamplerDesc) -> vk::SamplerCreateInfo<'static> {
    let filter = |f: Filter| match f {
        Filter::Nearest => vk::Filter::NEAREST,
        Filter::Linear => vk::Filter::LINEAR,
    };
    let wrap = |w: Wrap| match w {
        Wrap::Repeat => vk::SamplerAddressMode::REPEAT,
        Wrap::MirroredRepeat => vk::SamplerAddressMode::MIRRORED_REPEAT,
        Wrap::ClampToEdge => vk::SamplerAddressMode::CLAMP_TO_EDGE,
    };
    let (mipmap_mode, max_lod) = match s.mipmap {
        None => (vk::SamplerMipmapMode::NEAREST, 0.0),
        Some(Filter::Nearest) => (vk::SamplerMipmapMode::NEAREST, vk::LOD_CLAMP_NONE),
        Some(Filter::Linear) => (vk::SamplerMipmapMode::LINEAR, vk::LOD_CLAMP_NONE),
    };
    vk::SamplerCreateInfo::default()
        .mag_filter(filter(s.mag))
        .min_filter(filter(s.min))
        .mipmap_mode(mipmap_mode)
        .address_mode_u(wrap(s.wrap_s))
        .address_mode_v(wrap(s.wrap_t))
        .address_mode_w(vk::SamplerAddressMode::CLAMP_TO_EDGE)
        .min_lod(0.0)
        .max_lod(max_lod)
}

/// The texture's RGBA8 levels: the base, then (when its sampler uses mipmaps) each half-size level
/// down to 1 × 1.
fn mip_chain(t: &Texture) -> Vec<Vec<u8>> {
    let mut chain = vec![t.pixels.clone()];
    if t.sampler.mipmap.is_none() {
        return chain;
    }
    type Decode = fn(u8) -> f32;
    type Encode = fn(f32) -> u8;
    let (decode, encode): (Decode, Encode) = match t.color_space {
        ColorSpace::Srgb => (srgb_to_linear, linear_to_srgb),
        ColorSpace::Linear => (|c| c as f32 / 255.0, |c| (c * 255.0).round().clamp(0.0, 255.0) as u8),
    };
    let (mut w, mut h) = (t.width as usize, t.height as usize);
    while w > 1 || h > 1 {
        let above = chain.last().expect("the base level");
        let (nw, nh) = ((w / 2).max(1), (h / 2).max(1));
        let mut level = vec![0u8; nw * nh * 4];
        for y in 0..nh {
            for x in 0..nw {
                // The texels this one covers (one row or column at the 1-texel edge of an odd size).
                let xs = [(2 * x).min(w - 1), (2 * x + 1).min(w - 1)];
                let ys = [(2 * y).min(h - 1), (2 * y + 1).min(h - 1)];
                for c in 0..4 {
                    let mut sum = 0.0;
                    for yy in ys {
                        for xx in xs {
                            let v = above[(yy * w + xx) * 4 + c];
                            // Alpha is linear in every colour space.
                            sum += if c == 3 { v as f32 / 255.0 } else { decode(v) };
                        }
                    }
                    let mean = sum / 4.0;
                    level[(y * nw + x) * 4 + c] =
                        if c == 3 { (mean * 255.0).round().clamp(0.0, 255.0) as u8 } else { encode(mean) };
                }
            }
        }
        chain.push(level);
        (w, h) = (nw, nh);
    }
    chain
}

/// The sRGB transfer function's inverse (IEC 61966-2-1), per 8-bit code.
fn srgb_to_linear(c: u8) -> f32 {
    let c = c as f32 / 255.0;
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

fn linear_to_srgb(c: f32) -> u8 {
    let s = if c <= 0.003_130_8 { c * 12.92 } else { 1.055 * c.powf(1.0 / 2.4) - 0.055 };
    (s * 255.0).round().clamp(0.0, 255.0) as u8
}

#[cfg(test)]
mod tests {
    use super::*;

    fn texture(w: u32, h: u32, pixels: Vec<u8>, color_space: ColorSpace) -> Texture {
        Texture { name: "t".into(), width: w, height: h, pixels, color_space, sampler: SamplerDesc::default() }
    }

    #[test]
    fn a_mip_chain_halves_to_one_texel_averaging_in_linear_light() {
        // A 4 × 2 black-and-white checker: levels 2 × 1, then 1 × 1.
        let px: Vec<u8> = (0..8).flat_map(|i| if (i + i / 4) % 2 == 0 { [255u8; 4] } else { [0, 0, 0, 255] }).collect();
        let chain = mip_chain(&texture(4, 2, px, ColorSpace::Srgb));
        assert_eq!(chain.iter().map(Vec::len).collect::<Vec<_>>(), [32, 8, 4]);
        // Half white in linear light is sRGB 188, not 128.
        assert_eq!(&chain[2], &[188, 188, 188, 255]);
        let linear = mip_chain(&texture(2, 1, vec![255, 255, 255, 255, 0, 0, 0, 255], ColorSpace::Linear));
        assert_eq!(&linear[1], &[128, 128, 128, 255]);
    }

    #[test]
    fn without_mipmaps_only_the_base_level() {
        let mut t = texture(4, 4, vec![9; 64], ColorSpace::Srgb);
        t.sampler.mipmap = None;
        assert_eq!(mip_chain(&t).len(), 1);
    }
}
