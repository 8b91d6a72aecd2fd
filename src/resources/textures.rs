//! A scene's textures on the GPU: each [`Texture`] as a sampled image with its mip chain and a
//! sampler made from its glTF sampler, uploaded once, and each material's array of them that the
//! material-input shaders bind (`material_textures`, the white texel in a slot without a texture).
//!
//! Mip levels are made on the host, each level a box average of the one above in linear light
//! (sRGB texels decoded first, so that a checker averages to the grey it looks like from afar).
//! The box is 2 texels wide along an even side and n / ⌊n/2⌋ along an odd one (3 for 3, 2.5 for
//! 5: weights 0.4, 0.4, 0.2 | 0.2, 0.4, 0.4), so that every texel of a level counts in the next,
//! the last row and column of an odd size included, as a linear blit's would. A texture larger
//! than the device's maxImageDimension2D is halved the same way until it fits (its first mip
//! levels are skipped), with a warning.
//!
//! Each level goes straight into the staging buffer as it is made: the base level from the scene's
//! texels (borrowed, not copied), each level below row by row, keeping only the few rows of each
//! level that the next one still reads ([`each_level`]). The staging buffer holds at most
//! [`STAGING_BYTES`]; textures larger than that are copied through it in turn, in several
//! submissions, so that an upload holds the scene's texels once, the staging buffer and the
//! images, whatever the textures' size.

use crate::error::{Error, Result};
use crate::gpu::interface::{MATERIAL_TEXTURES, MAX_TEXTURES};
use crate::renderer::Context;
use crate::scene::surface::{ColorSpace, Filter, Sampler as SamplerDesc, Wrap};
use crate::scene::Texture;
use crate::vulkan::commands::{copy_buffer_to_mips, LevelRows};
use crate::vulkan::memory::MemoryLocation;
use crate::vulkan::{Access, Buffer, Image, Sampler, Tracker, Use};
use ash::vk;
use std::collections::HashMap;

/// The most bytes of texels staged at once. A scene's textures within it are staged whole and
/// copied in one submission; larger ones pass through one buffer of this size, filled and copied
/// in turn (a submission and its wait cost far less than filling 64 MiB).
const STAGING_BYTES: u64 = 64 << 20;

/// A scene's textures as the material-input shaders sample them.
pub struct GpuTextures {
    /// The scene's textures, in `Scene::textures` order, then the white texel.
    images: Vec<Image>,
    /// One sampler per distinct glTF sampler.
    samplers: Vec<Sampler>,
    /// Each image's sampler (an index into `samplers`).
    sampler_of: Vec<usize>,
    /// What was uploaded differently from the scene, one line per texture (a texture downscaled to
    /// the device's maxImageDimension2D); each is logged as a warning too.
    pub warnings: Vec<String>,
}

/// How a texture's alpha enters its mip levels.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AlphaUse {
    /// Alpha is one more channel (opaque materials' textures, emissive textures, normal maps): each
    /// channel is averaged on its own.
    Channel,
    /// Alpha is coverage (the base colour texture of a MASK or BLEND material): alpha is averaged
    /// on its own, the colour weighted by alpha (premultiplied, then divided again: the texels stay
    /// straight alpha, as glTF has them). A transparent texel's colour is never seen at the base
    /// level (MASK discards it, BLEND weighs it by 0), so averaging it in straight would bleed a
    /// colour no pixel shows into the edges; where the cutoff falls, on alpha, both ways agree.
    Coverage,
}

impl GpuTextures {
    /// Uploads `textures`, the mip levels of texture i made as `alpha[i]` says (Channel where
    /// `alpha` is short).
    pub fn new(ctx: &Context, textures: &[Texture], alpha: &[AlphaUse]) -> Result<Self> {
        if textures.len() > MAX_TEXTURES as usize - 1 {
            return Err(Error::InvalidScene(format!(
                "the scene uses {} textures; illume uploads at most {} (MAX_TEXTURES less the white texel)",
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
        let mut fits = Vec::new();
        let mut warnings = Vec::new();
        // The effective limit (VUID-VkImageCreateInfo-extent-02252: an image's width and height are
        // at most maxImageDimension2D).
        let max_side = device.capabilities.limits.max_image_dimension2_d;
        for t in &all {
            let fit = Fit::of(t, max_side);
            if fit.skipped > 0 {
                let line = format!(
                    "{}: {} × {} texels is larger than the device's maxImageDimension2D ({max_side}) allows; \
                     uploaded at {} × {} (its first {} mip levels left out)",
                    t.name, t.width, t.height, fit.width, fit.height, fit.skipped
                );
                log::warn!("{line}");
                warnings.push(line);
            }
            let format = match t.color_space {
                // The hardware decodes sRGB texels before filtering, as the glTF spec asks.
                ColorSpace::Srgb => vk::Format::R8G8B8A8_SRGB,
                ColorSpace::Linear => vk::Format::R8G8B8A8_UNORM,
            };
            let extent = vk::Extent2D { width: fit.width, height: fit.height };
            let usage = vk::ImageUsageFlags::SAMPLED | vk::ImageUsageFlags::TRANSFER_DST;
            images.push(Image::with_mips(device, extent, format, usage, fit.levels, &t.name)?);
            let next = samplers.len();
            let index = *known.entry(t.sampler).or_insert(next);
            if index == next {
                samplers.push(Sampler::new(device, &sampler_info(&t.sampler), &format!("sampler of {}", t.name))?);
            }
            sampler_of.push(index);
            fits.push(fit);
        }
        let total: u64 = fits.iter().map(Fit::bytes).sum();
        // At least one row of the widest level: rows are never split.
        let widest = fits.iter().map(|f| f.width as u64 * 4).max().unwrap_or(4);
        let mut staging = Staging::new(ctx, &images, total.min(STAGING_BYTES.max(widest)))?;
        for (i, (t, fit)) in all.iter().zip(&fits).enumerate() {
            let alpha = alpha.get(i).copied().unwrap_or(AlphaUse::Channel);
            each_level(t, alpha, *fit, |level, first_row, texels, width, rows| {
                staging.rows(i, level, first_row, texels, width, rows)
            })?;
        }
        staging.finish()?;
        Ok(GpuTextures { images, samplers, sampler_of, warnings })
    }

    /// Each texture's base level size as uploaded, in `Scene::textures` order, then the white texel's.
    pub fn extents(&self) -> Vec<vk::Extent2D> {
        self.images.iter().map(|i| i.extent).collect()
    }

    /// A material's texture array (`material_textures` in material_inputs.glsl): the textures of
    /// its base colour, emissive and normal map slots (`Scene::textures` indices), the white texel
    /// for NO_TEXTURE.
    pub fn material_bindings(
        &self,
        slots: [u32; MATERIAL_TEXTURES as usize],
    ) -> [(&Image, &Sampler); MATERIAL_TEXTURES as usize] {
        let white = self.images.len() - 1;
        slots.map(|t| {
            // NO_TEXTURE is past every texture: the white texel.
            let i = (t as usize).min(white);
            (&self.images[i], &self.samplers[self.sampler_of[i]])
        })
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

/// The upload's staging buffer and the copies recorded from it that wait for their submission.
struct Staging<'a> {
    ctx: &'a Context,
    /// The images being uploaded, each texture's and the white texel's.
    images: &'a [Image],
    buffer: Buffer,
    /// Bytes of `buffer` filled since the last submission.
    filled: u64,
    /// Per image, the rows in `buffer` waiting to be copied.
    parts: Vec<Vec<LevelRows>>,
    /// The images' layouts and writes, across submissions.
    tracker: Tracker,
}

impl<'a> Staging<'a> {
    fn new(ctx: &'a Context, images: &'a [Image], bytes: u64) -> Result<Self> {
        let buffer =
            Buffer::new(&ctx.device, bytes, vk::BufferUsageFlags::TRANSFER_SRC, MemoryLocation::Staging, "textures staging")?;
        Ok(Staging {
            ctx,
            images,
            buffer,
            filled: 0,
            parts: images.iter().map(|_| Vec::new()).collect(),
            tracker: Tracker::default(),
        })
    }

    /// Stages rows `first_row..first_row + height` of level `level` of image `image`, `texels`
    /// (width × height RGBA8, rows tightly packed), as many rows at a time as the buffer has room
    /// for, submitting what it holds when it is full. A part that continues the one staged just
    /// before it (the next rows of the same level, right after it in the buffer) extends that one.
    fn rows(&mut self, image: usize, level: u32, first_row: u32, texels: &[u8], width: u32, height: u32) -> Result<()> {
        let row = width as u64 * 4;
        if row > self.buffer.size {
            return Err(Error::Internal(format!("a {row}-byte row is wider than the {}-byte texture staging", self.buffer.size)));
        }
        let mut y = 0;
        while y < height {
            let room = (self.buffer.size - self.filled) / row;
            if room == 0 {
                self.submit(false)?;
                continue;
            }
            let rows = room.min((height - y) as u64) as u32;
            let bytes = &texels[(y as u64 * row) as usize..((y + rows) as u64 * row) as usize];
            self.buffer.write_at(self.filled, bytes)?;
            let part = LevelRows { offset: self.filled, level, first_row: first_row + y, rows };
            match self.parts[image].last_mut() {
                Some(last)
                    if (last.level, last.first_row + last.rows) == (level, part.first_row)
                        && last.offset + last.rows as u64 * row == part.offset =>
                {
                    last.rows += rows
                }
                _ => self.parts[image].push(part),
            }
            self.filled += bytes.len() as u64;
            y += rows;
        }
        Ok(())
    }

    /// Submits the last copies and leaves every image in the layout sampling reads.
    fn finish(mut self) -> Result<()> {
        self.submit(true)
    }

    /// Records and submits the copies of what the buffer holds (waiting for them: the buffer is
    /// filled again next), after the images' move to TRANSFER_DST_OPTIMAL (the first submission)
    /// or a barrier after the copies before; the last also moves them to the layout sampling reads.
    fn submit(&mut self, last: bool) -> Result<()> {
        let Staging { ctx, images, buffer, parts, tracker, .. } = self;
        let device = &ctx.device;
        ctx.submit("upload textures", |cmd| {
            let writes: Vec<Use> = images.iter().map(|i| Use::image(i, Access::TransferWrite)).collect();
            tracker.transition(device, cmd, "texture upload", &writes);
            for (image, parts) in images.iter().zip(parts.iter()) {
                copy_buffer_to_mips(device, cmd, buffer, image, parts);
            }
            if last {
                // The layout the fragment shaders sample in. Frames do not list textures among their
                // passes' uses: nothing writes them again, and this submission completes (the submit
                // waits) before any frame samples them.
                let reads: Vec<Use> = images.iter().map(|i| Use::image(i, Access::FragmentShaderSampledRead)).collect();
                tracker.transition(device, cmd, "texture upload", &reads);
            }
        })?;
        self.parts.iter_mut().for_each(Vec::clear);
        self.filled = 0;
        Ok(())
    }
}

/// How a texture is uploaded.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Fit {
    /// The first level's size: the texture's, halved until no side exceeds the device's limit.
    width: u32,
    height: u32,
    /// How many halvings of the texture were left out to fit the device.
    skipped: u32,
    /// How many levels are uploaded: down to 1 × 1 when the sampler uses mipmaps, else one.
    levels: u32,
}

impl Fit {
    fn of(t: &Texture, max_side: u32) -> Fit {
        let (mut width, mut height, mut skipped) = (t.width.max(1), t.height.max(1), 0);
        while (width > max_side || height > max_side) && (width, height) != (1, 1) {
            (width, height) = ((width / 2).max(1), (height / 2).max(1));
            skipped += 1;
        }
        // Halving (rounded down, at least 1) reaches 1 × 1 after ⌊log2 of the longer side⌋ steps.
        let levels = if t.sampler.mipmap.is_none() { 1 } else { u32::BITS - width.max(height).leading_zeros() };
        Fit { width, height, skipped, levels }
    }

    /// The uploaded levels' RGBA8 bytes.
    fn bytes(&self) -> u64 {
        (0..self.levels).map(|l| (self.width >> l).max(1) as u64 * (self.height >> l).max(1) as u64 * 4).sum()
    }
}

/// Makes the texture's levels as `fit` has them and hands them to `take` row by row as they are
/// made (level index among the uploaded ones, first row, RGBA8 texels of whole rows, width, rows):
/// the texture's own texels whole, then each level below one row at a time. A row is made as soon
/// as the rows of the level above that it reads are, and a level keeps only the rows the level
/// below still reads (at most a few: a box is at most 3 rows tall), so that no level is held whole
/// but the texture's own.
fn each_level(
    t: &Texture,
    alpha: AlphaUse,
    fit: Fit,
    mut take: impl FnMut(u32, u32, &[u8], u32, u32) -> Result<()>,
) -> Result<()> {
    let made = (fit.skipped + fit.levels) as usize;
    let uploaded = |k: usize| (k >= fit.skipped as usize).then(|| k as u32 - fit.skipped);
    if let Some(level) = uploaded(0) {
        take(level, 0, &t.pixels, t.width, t.height)?;
    }
    // levels[k - 1]: level k, made from level k - 1 (the texture's texels for k = 1).
    let (mut w, mut h) = (t.width as usize, t.height as usize);
    let mut levels = Vec::new();
    for _ in 1..made {
        let halving = Halving::new(w, h, t.color_space, alpha);
        (w, h) = (halving.nw, halving.nh);
        levels.push(Rows { halving, first: 0, kept: Vec::new(), made: 0 });
    }
    let Some(rows_of_level_1) = levels.first().map(|l| l.halving.nh) else { return Ok(()) };
    for _ in 0..rows_of_level_1 {
        // One more row of level 1, then as many rows of each level below as the rows above allow.
        for k in 1..made {
            let (above, below) = levels.split_at_mut(k - 1);
            let (mut above, level) = (above.last_mut(), &mut below[0]);
            let (src, first, ready, until) = match &above {
                // Level 1 reads the texture's texels, all there: one row of it per pass.
                None => (&t.pixels[..], 0, usize::MAX, level.made + 1),
                Some(a) => (&a.kept[..], a.first, a.made, level.halving.nh),
            };
            while level.made < until.min(level.halving.nh) {
                let y = level.made;
                let ys = footprint(level.halving.h, level.halving.nh, y);
                if ys.iter().any(|&(row, _)| row >= ready) {
                    break;
                }
                let row: Vec<u8> = (0..level.halving.nw).flat_map(|x| level.halving.texel(src, first, &ys, x)).collect();
                if let Some(l) = uploaded(k) {
                    take(l, y as u32, &row, level.halving.nw as u32, 1)?;
                }
                level.made += 1;
                if k + 1 < made {
                    level.kept.extend_from_slice(&row);
                }
            }
            // Drop the rows of the level above that this level's next row no longer reads.
            if let Some(a) = above.as_mut() {
                let needed = if level.made < level.halving.nh {
                    footprint(level.halving.h, level.halving.nh, level.made)[0].0
                } else {
                    a.made
                };
                let row_bytes = a.halving.nw * 4;
                let drop = needed.saturating_sub(a.first).min(a.kept.len() / row_bytes);
                a.kept.drain(..drop * row_bytes);
                a.first += drop;
            }
        }
    }
    Ok(())
}

/// A level made row by row: what makes it from the level above, and the rows of it kept for the
/// level below.
struct Rows {
    halving: Halving,
    /// The index of the first kept row, and the kept rows (RGBA8, whole rows).
    first: usize,
    kept: Vec<u8>,
    /// Rows made so far.
    made: usize,
}

/// An 8-bit code to linear light, and back.
type Decode = fn(u8) -> f32;
type Encode = fn(f32) -> u8;

/// How one level's texels are averaged into the next's.
struct Halving {
    /// The level's size, and the next's.
    w: usize,
    h: usize,
    nw: usize,
    nh: usize,
    decode: Decode,
    encode: Encode,
    alpha: AlphaUse,
    /// Each destination column's footprint along x (the same for every row).
    xs: Vec<Vec<(usize, f32)>>,
}

fn unorm(c: f32) -> u8 {
    (c * 255.0).round().clamp(0.0, 255.0) as u8
}

impl Halving {
    fn new(w: usize, h: usize, color_space: ColorSpace, alpha: AlphaUse) -> Self {
        let (decode, encode): (Decode, Encode) = match color_space {
            ColorSpace::Srgb => (srgb_to_linear, linear_to_srgb),
            ColorSpace::Linear => (|c| c as f32 / 255.0, unorm),
        };
        let (nw, nh) = ((w / 2).max(1), (h / 2).max(1));
        let xs = (0..nw).map(|x| footprint(w, nw, x)).collect();
        Halving { w, h, nw, nh, decode, encode, alpha, xs }
    }

    /// Destination texel (x, y): the weighted mean of its footprint in `above` along both axes
    /// (weight = the product of the two), in linear light. `ys` is row y's footprint along y;
    /// `above` holds the level's rows from row `first` on.
    fn texel(&self, above: &[u8], first: usize, ys: &[(usize, f32)], x: usize) -> [u8; 4] {
        // Σ weight × colour, Σ weight × alpha × colour, Σ weight × alpha.
        let (mut straight, mut premultiplied, mut coverage) = ([0.0f32; 3], [0.0f32; 3], 0.0f32);
        for &(yy, wy) in ys {
            for &(xx, wx) in &self.xs[x] {
                let texel = &above[((yy - first) * self.w + xx) * 4..][..4];
                let weight = wx * wy;
                // Alpha is linear in every colour space.
                let a = texel[3] as f32 / 255.0;
                for c in 0..3 {
                    let v = (self.decode)(texel[c]);
                    straight[c] += weight * v;
                    premultiplied[c] += weight * a * v;
                }
                coverage += weight * a;
            }
        }
        let colour = match self.alpha {
            AlphaUse::Coverage if coverage > 0.0 => premultiplied.map(|v| v / coverage),
            // Nothing covered (or alpha is no coverage): the plain mean.
            _ => straight,
        };
        let mut out = [0u8; 4];
        for c in 0..3 {
            out[c] = (self.encode)(colour[c]);
        }
        out[3] = unorm(coverage);
        out
    }
}

/// The source texels that destination texel `x` covers along an axis of `n` source and `m`
/// destination texels (m = ⌊n/2⌋, or 1), with their weights: the box [x·n/m, (x+1)·n/m), so each
/// source texel's share of it. Exact in units of 1/m texel; the weights sum to 1.
fn footprint(n: usize, m: usize, x: usize) -> Vec<(usize, f32)> {
    let (lo, hi) = (x * n, (x + 1) * n);
    (lo / m..hi.div_ceil(m))
        .map(|i| (i, (hi.min((i + 1) * m) - lo.max(i * m)) as f32 / n as f32))
        .filter(|&(_, weight)| weight > 0.0)
        .collect()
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

    /// A texture's levels as uploaded, collected.
    struct MipChain {
        levels: Vec<Vec<u8>>,
        width: u32,
        height: u32,
        skipped: u32,
    }

    fn mip_chain(t: &Texture, alpha: AlphaUse, max_side: u32) -> MipChain {
        let fit = Fit::of(t, max_side);
        let mut levels: Vec<Vec<u8>> = Vec::new();
        each_level(t, alpha, fit, |level, first_row, texels, w, rows| {
            assert_eq!(texels.len(), w as usize * rows as usize * 4);
            if level as usize == levels.len() {
                levels.push(Vec::new());
            }
            // Each level's rows in order, after the levels above began.
            let l = &mut levels[level as usize];
            assert_eq!(l.len(), first_row as usize * w as usize * 4, "level {level} row {first_row}");
            l.extend_from_slice(texels);
            Ok(())
        })
        .unwrap();
        assert_eq!(levels.len() as u32, fit.levels);
        assert_eq!(levels.iter().map(|l| l.len() as u64).sum::<u64>(), fit.bytes());
        MipChain { levels, width: fit.width, height: fit.height, skipped: fit.skipped }
    }

    fn levels(t: &Texture) -> Vec<Vec<u8>> {
        mip_chain(t, AlphaUse::Channel, u32::MAX).levels
    }

    /// A w × h texture of texels that differ (a hash of their index), alpha 0 in places.
    fn noise(w: u32, h: u32, color_space: ColorSpace) -> Texture {
        let px = (0..w * h * 4).map(|i| (i.wrapping_mul(2_654_435_761) >> 13) as u8).collect();
        texture(w, h, px, color_space)
    }

    /// The level below `above` (w × h texels), made whole: what the rows made one by one must equal.
    fn half(above: &[u8], w: usize, h: usize, color_space: ColorSpace, alpha: AlphaUse) -> Vec<u8> {
        let k = Halving::new(w, h, color_space, alpha);
        let k = &k;
        (0..k.nh).flat_map(|y| (0..k.nw).flat_map(move |x| k.texel(above, 0, &footprint(h, k.nh, y), x))).collect()
    }

    #[test]
    fn levels_made_row_by_row_are_the_halves_of_the_levels_above() {
        for (w, h) in (1..24).flat_map(|w| (1..24).map(move |h| (w, h))) {
            for (color_space, alpha) in [(ColorSpace::Srgb, AlphaUse::Coverage), (ColorSpace::Linear, AlphaUse::Channel)] {
                let t = noise(w, h, color_space);
                let chain = mip_chain(&t, alpha, u32::MAX);
                let (mut lw, mut lh) = (w as usize, h as usize);
                for l in 1..chain.levels.len() {
                    assert_eq!(chain.levels[l], half(&chain.levels[l - 1], lw, lh, color_space, alpha), "{w} × {h} level {l}");
                    (lw, lh) = ((lw / 2).max(1), (lh / 2).max(1));
                }
            }
        }
    }

    #[test]
    fn each_level_is_the_half_of_the_one_above() {
        let t = noise(37, 20, ColorSpace::Srgb);
        let chain = mip_chain(&t, AlphaUse::Coverage, u32::MAX);
        let sizes: Vec<(usize, usize)> = [(37, 20), (18, 10), (9, 5), (4, 2), (2, 1), (1, 1)].into();
        assert_eq!(chain.levels.len(), sizes.len());
        for (l, pair) in sizes.windows(2).enumerate() {
            let (w, h) = pair[0];
            assert_eq!(
                chain.levels[l + 1],
                half(&chain.levels[l], w, h, ColorSpace::Srgb, AlphaUse::Coverage),
                "level {}",
                l + 1
            );
        }
    }

    /// w × h opaque linear texels, white where `white(x, y)`, else black.
    fn black_and_white(w: u32, h: u32, white: impl Fn(u32, u32) -> bool) -> Texture {
        let px = (0..h).flat_map(|y| (0..w).map(move |x| (x, y))).flat_map(|(x, y)| {
            let v = if white(x, y) { 255 } else { 0 };
            [v, v, v, 255]
        });
        texture(w, h, px.collect(), ColorSpace::Linear)
    }

    #[test]
    fn a_mip_chain_halves_to_one_texel_averaging_in_linear_light() {
        // A 4 × 2 black-and-white checker: levels 2 × 1, then 1 × 1.
        let px: Vec<u8> = (0..8).flat_map(|i| if (i + i / 4) % 2 == 0 { [255u8; 4] } else { [0, 0, 0, 255] }).collect();
        let chain = levels(&texture(4, 2, px, ColorSpace::Srgb));
        assert_eq!(chain.iter().map(Vec::len).collect::<Vec<_>>(), [32, 8, 4]);
        // Half white in linear light is sRGB 188, not 128.
        assert_eq!(&chain[2], &[188, 188, 188, 255]);
        let linear = levels(&texture(2, 1, vec![255, 255, 255, 255, 0, 0, 0, 255], ColorSpace::Linear));
        assert_eq!(&linear[1], &[128, 128, 128, 255]);
    }

    #[test]
    fn without_mipmaps_only_the_base_level() {
        let mut t = texture(4, 4, vec![9; 64], ColorSpace::Srgb);
        t.sampler.mipmap = None;
        assert_eq!(levels(&t).len(), 1);
    }

    #[test]
    fn the_last_column_and_row_of_an_odd_size_count_in_the_next_level() {
        // 3 × 1, only the last texel white: level 1 is a third white.
        let chain = levels(&black_and_white(3, 1, |x, _| x == 2));
        assert_eq!(&chain[1], &[85, 85, 85, 255]);
        // 5 × 3, the last column and the last row white: level 1 is 2 × 1. Along x the boxes are
        // 2.5 texels wide (weights 0.4, 0.4, 0.2 | 0.2, 0.4, 0.4), along y 3 (a third each):
        // left 1/3 white (the bottom row), right 0.4·2/3 + 1/3 = 0.6.
        let chain = levels(&black_and_white(5, 3, |x, y| x == 4 || y == 2));
        assert_eq!(chain[1].len(), 2 * 4);
        assert_eq!(&chain[1][..4], &[85, 85, 85, 255]);
        assert_eq!(&chain[1][4..], &[153, 153, 153, 255]);
        assert_eq!(&chain[2], &[119, 119, 119, 255], "(1/3 + 0.6) / 2 of white");
    }

    #[test]
    fn every_source_texel_has_a_share_and_each_box_weighs_one() {
        for n in 1..40 {
            let m = (n / 2).max(1);
            let mut share = vec![0.0f32; n];
            for x in 0..m {
                let f = footprint(n, m, x);
                let total: f32 = f.iter().map(|&(_, w)| w).sum();
                assert!((total - 1.0).abs() < 1e-6, "n {n}, x {x}: {total}");
                for (i, w) in f {
                    share[i] += w;
                }
            }
            // Each texel contributes m / n of one destination texel in all.
            assert!(share.iter().all(|&s| (s - m as f32 / n as f32).abs() < 1e-6), "n {n}: {share:?}");
        }
        assert_eq!(footprint(5, 2, 0), [(0, 0.4), (1, 0.4), (2, 0.2)]);
    }

    #[test]
    fn coverage_keeps_transparent_texels_colour_out_and_averages_alpha_alike() {
        // Opaque red beside transparent green.
        let t = texture(2, 1, vec![255, 0, 0, 255, 0, 255, 0, 0], ColorSpace::Linear);
        assert_eq!(&mip_chain(&t, AlphaUse::Coverage, u32::MAX).levels[1], &[255, 0, 0, 128]);
        assert_eq!(&mip_chain(&t, AlphaUse::Channel, u32::MAX).levels[1], &[128, 128, 0, 128]);
        // Nothing covered: the plain mean.
        let t = texture(2, 1, vec![255, 0, 0, 0, 0, 255, 0, 0], ColorSpace::Linear);
        assert_eq!(&mip_chain(&t, AlphaUse::Coverage, u32::MAX).levels[1], &[128, 128, 0, 0]);
    }

    #[test]
    fn a_texture_larger_than_the_device_allows_starts_at_the_level_that_fits() {
        let t = black_and_white(32, 20, |x, y| (x + y) % 2 == 0);
        let chain = mip_chain(&t, AlphaUse::Channel, 8);
        assert_eq!((chain.width, chain.height, chain.skipped), (8, 5, 2));
        let full = levels(&t);
        assert_eq!(chain.levels, full[2..]);
        let mut once = t.clone();
        once.sampler.mipmap = None;
        let chain = mip_chain(&once, AlphaUse::Channel, 8);
        assert_eq!((chain.levels.len(), chain.skipped), (1, 2));
        assert_eq!(chain.levels[0], full[2]);
    }
}
