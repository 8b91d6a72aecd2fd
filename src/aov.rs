//! Arbitrary output variables (AOVs): what the G-buffer knows about each pixel, in the units a
//! dataset wants — depth along the camera axis in scene units, world-space normals and positions,
//! the material's diffuse colour, integer ids, coverage.
//!
//! They come from a frame that reads its G-buffer back ([`frame_options`]): every mesh through the
//! G-buffer (whatever method lit the image; the geometry is the same), positions as view depth
//! rebuilt on the pixel rays in f64 and normals as f32 xyz, so that depth and normals are as precise
//! as f32 storage allows (checked against the f64 truth in tests/aov.rs).

use crate::camera::View;
use crate::error::{Error, Result};
use crate::gbuffer_layout::{GBufferLayout, NormalEncoding, PositionEncoding};
use crate::gpu::interface::material_word;
use crate::options::{GBufferRead, Named, RenderOptions, Shading, ShadingMethod};
use crate::output::ExrCompression;
use crate::passes::readback::GBufferReadback;
use crate::scene::Scene;
use glam::DVec3;

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize)]
pub enum Aov {
    /// View-space distance along the camera's axis, scene units; +∞ where nothing is hit.
    Depth,
    /// World-space unit normal, as shaded (two-sided surfaces seen from behind: flipped); 0 where
    /// nothing is hit or the surface has no usable normal.
    Normal,
    /// World-space position; 0 where nothing is hit.
    Position,
    /// The material's diffuse colour kd (linear RGB); 0 where nothing is hit.
    Albedo,
    /// The material index (glTF order; the default material last); `u32::MAX` where nothing is hit.
    Material,
    /// The mesh primitive instance ([`Scene::meshes`] order); `u32::MAX` where nothing is hit.
    Mesh,
    /// 1 where a surface covers the pixel centre, else 0.
    Coverage,
}

impl Named for Aov {
    const ALL: &'static [Self] = &[Aov::Depth, Aov::Normal, Aov::Position, Aov::Albedo, Aov::Material, Aov::Mesh, Aov::Coverage];
    fn name(self) -> &'static str {
        match self {
            Aov::Depth => "depth",
            Aov::Normal => "normal",
            Aov::Position => "position",
            Aov::Albedo => "albedo",
            Aov::Material => "material",
            Aov::Mesh => "mesh",
            Aov::Coverage => "coverage",
        }
    }
    fn help(self) -> &'static str {
        match self {
            Aov::Depth => "distance along the camera axis (scene units, +inf where empty)",
            Aov::Normal => "world-space unit normal",
            Aov::Position => "world-space position",
            Aov::Albedo => "the surface's diffuse colour: kd × base-colour texture × COLOR_0, linear",
            Aov::Material => "material index (u32, 4294967295 where empty)",
            Aov::Mesh => "mesh primitive instance index (u32, 4294967295 where empty)",
            Aov::Coverage => "1 where a surface covers the pixel centre, else 0",
        }
    }
}

/// One layer's channels, row-major, top row first.
#[derive(Clone, Debug, PartialEq)]
pub enum Samples {
    F32(Vec<f32>),
    U32(Vec<u32>),
}

/// An AOV as named channels: what an EXR layer holds.
#[derive(Clone, Debug, PartialEq)]
pub struct Layer {
    pub name: &'static str,
    pub channels: Vec<(&'static str, Samples)>,
}

/// The G-buffer layout of an AOV frame: depth rebuilt in f64 on the pixel rays (as precise as
/// RGBA32F positions, at a quarter of the bytes), normals as f32 xyz (the octahedral default is
/// within 0.05°, not the 1e-5 a dataset's normals should hold).
pub const LAYOUT: GBufferLayout = GBufferLayout { position: PositionEncoding::Depth, normal: NormalEncoding::F32 };

/// The options of the frame the AOVs come from: `options` with every mesh through the G-buffer in
/// [`LAYOUT`], read back (with mesh ids when `aovs` has [`Aov::Mesh`]).
pub fn frame_options(options: &RenderOptions, aovs: &[Aov]) -> RenderOptions {
    let read = if aovs.contains(&Aov::Mesh) { GBufferRead::SurfacesAndMeshes } else { GBufferRead::Surfaces };
    RenderOptions { shading: Shading::All(ShadingMethod::Phong), layout: LAYOUT, read_gbuffer: read, ..options.clone() }
}

/// Whether a frame rendered with `options` gives the same lit image as the AOV frame, so that one
/// frame can give both.
pub fn frame_gives_aovs(options: &RenderOptions) -> bool {
    matches!(options.shading, Shading::All(ShadingMethod::Phong)) && options.layout == LAYOUT
}

/// The layers of `aovs` from a G-buffer read back through `view` of `scene`.
pub fn layers(aovs: &[Aov], g: &GBufferReadback, view: &View, scene: &Scene) -> Result<Vec<Layer>> {
    let n = (view.width * view.height) as usize;
    if g.position.len() != n || g.normal.len() != n || g.material.len() != n {
        return Err(Error::Options("the G-buffer read back does not match the view's size".into()));
    }
    let eye = view.eye();
    let forward = view.camera_to_world.transform_vector3(DVec3::NEG_Z).normalize();
    let covered = |i: usize| material_word::is_geometry(g.material[i]);
    let xyz = |f: &dyn Fn(usize) -> [f32; 3]| -> Vec<(&'static str, Samples)> {
        let mut c = [Vec::with_capacity(n), Vec::with_capacity(n), Vec::with_capacity(n)];
        for i in 0..n {
            let v = if covered(i) { f(i) } else { [0.0; 3] };
            for (channel, value) in c.iter_mut().zip(v) {
                channel.push(value);
            }
        }
        let [x, y, z] = c;
        vec![("X", Samples::F32(x)), ("Y", Samples::F32(y)), ("Z", Samples::F32(z))]
    };
    let relative = |i: usize| DVec3::from(g.position[i].map(f64::from));
    let mut out = Vec::with_capacity(aovs.len());
    for &aov in aovs {
        let channels = match aov {
            Aov::Depth => {
                let depth = (0..n).map(|i| if covered(i) { relative(i).dot(forward) as f32 } else { f32::INFINITY });
                vec![("Z", Samples::F32(depth.collect()))]
            }
            Aov::Normal => xyz(&|i| if material_word::has_normal(g.material[i]) { g.normal[i] } else { [0.0; 3] }),
            Aov::Position => xyz(&|i| (relative(i) + eye).as_vec3().to_array()),
            Aov::Albedo => {
                // kd, times the pixel's base-colour texel and vertex colour where the scene has them.
                let mut channels = xyz(&|i| {
                    let m = material_word::material(g.material[i]) as usize;
                    let tint = g.tint.as_ref().map_or(glam::Vec3::ONE, |t| glam::Vec3::from(t[i]));
                    scene.materials.get(m).map_or([0.0; 3], |m| (m.kd.as_vec3() * tint).to_array())
                });
                for ((name, _), rgb) in channels.iter_mut().zip(["R", "G", "B"]) {
                    *name = rgb;
                }
                channels
            }
            Aov::Material => {
                let ids = (0..n).map(|i| if covered(i) { material_word::material(g.material[i]) } else { u32::MAX });
                vec![("id", Samples::U32(ids.collect()))]
            }
            Aov::Mesh => {
                let Some(mesh) = &g.mesh else {
                    return Err(Error::Options("the mesh AOV needs a frame that read mesh ids back".into()));
                };
                vec![("id", Samples::U32(mesh.clone()))]
            }
            Aov::Coverage => vec![("A", Samples::F32((0..n).map(|i| if covered(i) { 1.0 } else { 0.0 }).collect()))],
        };
        out.push(Layer { name: aov.name(), channels });
    }
    Ok(out)
}

/// About how many bytes of host memory one image with `aovs` holds at its peak at `width` ×
/// `height`, for checking before its frame renders: the larger of its two phases, measured (with
/// all seven AOVs at 4096², docs/batch.md gives the figures).
/// - The frame: its targets, the lit image and the G-buffer read back (each as staged and as decoded, with the
///   material inputs' tint and the mesh ids), and the layers made from them.
/// - The encoding ([`encode_exr_owned`]): the targets and staging buffers, which the batch keeps for
///   the next frame, the lit image, the layers, the encoder's copy of the lit image's RGB and the
///   encoded file — at most the samples' size whatever the compression (a block that would not
///   shrink is stored), so the figure holds for every [`ExrCompression`]; the compressor's blocks
///   in flight (a few scan lines each) are not counted.
pub fn host_bytes(width: u32, height: u32, aovs: &[Aov]) -> u64 {
    let (frame, encoding, _) = per_pixel(aovs);
    u64::from(width) * u64::from(height) * frame.max(encoding)
}

/// About how many bytes of host memory a finished image with `aovs` holds of its own until its
/// files are written (queued for a worker, or being encoded): the encoding phase of
/// [`host_bytes`] without the targets and staging buffers, which the batch keeps once.
pub fn held_bytes(width: u32, height: u32, aovs: &[Aov]) -> u64 {
    u64::from(width) * u64::from(height) * per_pixel(aovs).2
}

/// Bytes per pixel of [`host_bytes`]'s two phases and of [`held_bytes`]: (the frame, the
/// encoding, what the encoding holds of its own).
fn per_pixel(aovs: &[Aov]) -> (u64, u64, u64) {
    let layers: u64 = aovs
        .iter()
        .map(|a| match a {
            Aov::Depth | Aov::Material | Aov::Mesh | Aov::Coverage => 4,
            Aov::Normal | Aov::Position | Aov::Albedo => 12,
        })
        .sum();
    let mesh = if aovs.contains(&Aov::Mesh) { 4 } else { 0 };
    // Staged: RGBA32F lit, R32F depth, RGBA32F normal, material word, tint, mesh ids.
    let staged = 16 + 4 + 16 + 4 + 16 + mesh;
    // Decoded: lit RGBA, position and normal xyz, material word, tint xyz, mesh ids.
    let decoded = 16 + 12 + 12 + 4 + 12 + mesh;
    // The frame's targets (G-buffer, lit and depth images): device memory, but host memory on a
    // CPU device such as lavapipe.
    let targets = 64 + mesh;
    let frame = targets + staged + decoded + layers;
    // What one finished image holds of its own while a worker encodes it: the lit image, the
    // layers, the encoder's RGB copy and the encoded file; the targets and staging buffers beside
    // it are the batch's, kept once for the next frame.
    let own = 16 + layers + 12 + (layers + 12);
    (frame, targets + staged + own, own)
}

/// One EXR file of `layers` (and first the lit image as layer `beauty`, channels R, G, B, when
/// given): each layer its own part, named as the AOV, f32 or u32 samples, compressed as
/// `compression` says (every choice lossless).
pub fn encode_exr(
    width: u32,
    height: u32,
    beauty: Option<&[[f32; 4]]>,
    layers: &[&Layer],
    compression: ExrCompression,
) -> std::result::Result<Vec<u8>, String> {
    encode_exr_owned(width, height, beauty, layers.iter().map(|l| (*l).clone()).collect(), compression)
}

/// [`encode_exr`] of layers the caller gives up: their samples become the file's without a copy.
pub fn encode_exr_owned(
    width: u32,
    height: u32,
    beauty: Option<&[[f32; 4]]>,
    layers: Vec<Layer>,
    compression: ExrCompression,
) -> std::result::Result<Vec<u8>, String> {
    encode_exr_with_view(width, height, beauty, layers, compression, None)
}

/// The header attribute holding the view an EXR was rendered through: the JSON text of
/// [`crate::camera::ViewMetadata`] (f64 values in full, which the f32 matrix attributes would round).
pub const VIEW_ATTRIBUTE: &str = "illume:view";

/// [`encode_exr_owned`] with `view`, when given, in every part's header as [`VIEW_ATTRIBUTE`].
pub fn encode_exr_with_view(
    width: u32,
    height: u32,
    beauty: Option<&[[f32; 4]]>,
    layers: Vec<Layer>,
    compression: ExrCompression,
    view: Option<&crate::camera::ViewMetadata>,
) -> std::result::Result<Vec<u8>, String> {
    use exr::prelude::{AnyChannel, AnyChannels, FlatSamples, ImageAttributes, IntegerBounds, LayerAttributes, WritableImage};
    let size = (width as usize, height as usize);
    let n = size.0 * size.1;
    let part = |name: &str, channels: Vec<AnyChannel<FlatSamples>>| {
        exr::prelude::Layer::new(size, LayerAttributes::named(name), compression.encoding(), AnyChannels::sort(channels.into()))
    };
    let mut parts = Vec::with_capacity(layers.len() + 1);
    let mut samples = 0;
    if let Some(pixels) = beauty {
        if pixels.len() != n {
            return Err("pixel count does not match the image size".into());
        }
        let channel = |name: &str, c: usize| AnyChannel::new(name, FlatSamples::F32(pixels.iter().map(|p| p[c]).collect()));
        parts.push(part("beauty", vec![channel("R", 0), channel("G", 1), channel("B", 2)]));
        samples += 3 * n;
    }
    for layer in layers {
        let channels = layer
            .channels
            .into_iter()
            .map(|(name, samples)| {
                let samples = match samples {
                    Samples::F32(v) if v.len() == n => FlatSamples::F32(v),
                    Samples::U32(v) if v.len() == n => FlatSamples::U32(v),
                    _ => return Err(format!("the {} layer's size does not match the image", layer.name)),
                };
                Ok(AnyChannel::new(name, samples))
            })
            .collect::<std::result::Result<Vec<_>, String>>()?;
        samples += channels.len() * n;
        parts.push(part(layer.name, channels));
    }
    // Room for the samples stored as they are (what every compression falls back to where it
    // would not shrink a block), the headers, and per block (at most a scan line or a 64×64 tile)
    // its offset and chunk header (at most 28 bytes): the file never grows by doubling, and pages
    // not written take no memory.
    let blocks = size.1.max(size.0.div_ceil(64) * size.1.div_ceil(64));
    let room = samples * 4 + blocks * 28 * parts.len() + (1 << 16);
    let mut attributes = ImageAttributes::new(IntegerBounds::from_dimensions(size));
    if let Some(view) = view {
        let json = serde_json::to_string(view).map_err(|e| format!("encoding the view failed: {e}"))?;
        // JSON of numbers and ASCII names: always a valid EXR text.
        let text = exr::meta::attribute::Text::new_or_none(json).ok_or("the view is not EXR text")?;
        attributes.other.insert(VIEW_ATTRIBUTE.into(), exr::meta::attribute::AttributeValue::Text(text));
    }
    let image = exr::prelude::Image::from_layers(attributes, parts);
    let mut bytes = std::io::Cursor::new(Vec::with_capacity(room));
    image.write().to_buffered(&mut bytes).map_err(|e| format!("encoding failed: {e}"))?;
    Ok(bytes.into_inner())
}

/// A file of one image's AOVs: what it holds and how it is encoded.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum FileFormat {
    /// An EXR of its layers ([`encode_exr`]).
    Exr,
    /// The depth layer as a 16-bit greyscale PNG ([`encode_depth_png16`]).
    DepthPng16 {
        /// PNG units per scene unit: the value is round(depth × scale) (1000 for millimetres of a
        /// scene in metres).
        scale: f64,
    },
    /// The depth layer as a NumPy `.npy` ([`encode_npy`]).
    DepthNpy,
}

/// The highest value a 16-bit PNG holds: depths at or beyond 65535 / scale are clamped to it.
pub const PNG16_MAX: u16 = u16::MAX;

/// A depth channel (`width` × `height`, top row first) as a 16-bit greyscale PNG: each pixel
/// round(depth × `scale`), clamped to [`PNG16_MAX`] where that is larger; 0 where no surface covers
/// the pixel (depth +∞) and where depth is not a number. Covered pixels are never 0 unless
/// depth × scale rounds to 0 (a surface within 0.5 / scale of the eye).
pub fn encode_depth_png16(width: u32, height: u32, depth: &[f32], scale: f64) -> std::result::Result<Vec<u8>, String> {
    use image::ImageEncoder;
    if depth.len() != width as usize * height as usize {
        return Err("the depth layer's size does not match the image".into());
    }
    let value = |d: f32| -> u16 {
        if !d.is_finite() {
            return 0;
        }
        (f64::from(d) * scale).round().clamp(0.0, f64::from(PNG16_MAX)) as u16
    };
    // The encoder takes native-endian samples and stores them big-endian, as PNG does.
    let bytes: Vec<u8> = depth.iter().flat_map(|&d| value(d).to_ne_bytes()).collect();
    let mut out = Vec::with_capacity(bytes.len() / 2 + 1024);
    let encoder = image::codecs::png::PngEncoder::new(&mut out);
    encoder.write_image(&bytes, width, height, image::ExtendedColorType::L16).map_err(|e| format!("encoding failed: {e}"))?;
    Ok(out)
}

/// A depth channel as NumPy's `.npy` format 1.0: float32 little-endian (`<f4`), C order, shape
/// (height, width), +∞ where no surface covers the pixel — the EXR layer's values, bit for bit. The
/// header is written here (the format is a magic string, a version, a length and a Python dict
/// literal: no crate needed), padded with spaces to a multiple of 64 bytes as NumPy writes it.
pub fn encode_npy(width: u32, height: u32, depth: &[f32]) -> std::result::Result<Vec<u8>, String> {
    if depth.len() != width as usize * height as usize {
        return Err("the depth layer's size does not match the image".into());
    }
    let mut header = format!("{{'descr': '<f4', 'fortran_order': False, 'shape': ({height}, {width}), }}");
    // magic (6) + version (2) + header length (2) + header, ending in a newline.
    let pad = (64 - (10 + header.len() + 1) % 64) % 64;
    header.extend(std::iter::repeat_n(' ', pad));
    header.push('\n');
    let mut out = Vec::with_capacity(10 + header.len() + depth.len() * 4);
    out.extend_from_slice(b"\x93NUMPY\x01\x00");
    out.extend_from_slice(&(header.len() as u16).to_le_bytes());
    out.extend_from_slice(header.as_bytes());
    for d in depth {
        out.extend_from_slice(&d.to_le_bytes());
    }
    Ok(out)
}

/// The (height, width) a `.npy` header of [`encode_npy`]'s form gives, and the offset of its data.
pub fn npy_shape(head: &[u8]) -> Option<((u32, u32), usize)> {
    if head.get(..8)? != b"\x93NUMPY\x01\x00" {
        return None;
    }
    let len = u16::from_le_bytes(head.get(8..10)?.try_into().ok()?) as usize;
    let dict = std::str::from_utf8(head.get(10..10 + len)?).ok()?;
    if !dict.contains("'descr': '<f4'") || !dict.contains("'fortran_order': False") {
        return None;
    }
    let shape = dict.split_once("'shape': (")?.1.split_once(')')?.0;
    let (h, w) = shape.split_once(',')?;
    Some(((h.trim().parse().ok()?, w.trim().parse().ok()?), 10 + len))
}
