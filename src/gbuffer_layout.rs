//! The G-buffer layout: which image formats hold positions and normals. A choice, not a constant:
//! the shaders are compiled once per layout (build.rs) and the chart measures what each one costs.

use crate::gpu::CameraParams;
use crate::options::Named;
use crate::vulkan::capabilities::{format_bytes, Feature, FormatUse, Need};
use ash::vk;
use glam::{Mat3, Vec2, Vec3};

/// How positions are stored. Always camera-relative: the eye is the origin, so precision does not
/// depend on where the scene sits in the world.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, serde::Serialize)]
pub enum PositionEncoding {
    /// RGBA32F, 16 bytes per pixel.
    F32,
    /// RGBA16F, 8 bytes per pixel (≈ 3 significant decimal digits).
    F16,
    /// R32F view depth, 4 bytes per pixel; the lighting pass rebuilds the position from the pixel ray.
    /// The default: as precise as RGBA32F positions at a quarter of the bytes (measured by
    /// crates/lab/tests/gbuffer_layouts.rs).
    #[default]
    Depth,
}

/// How normals are stored.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, serde::Serialize)]
pub enum NormalEncoding {
    /// xyz in RGBA16F, 8 bytes per pixel.
    F16,
    /// xyz in RGBA32F, 16 bytes per pixel.
    F32,
    /// Octahedral map in RG16_SNORM, 4 bytes per pixel (Cigolle et al. 2014). The default: more
    /// precise than RGBA16F xyz at half the bytes.
    #[default]
    Oct16,
}

impl Named for PositionEncoding {
    const ALL: &'static [Self] = &[PositionEncoding::F32, PositionEncoding::F16, PositionEncoding::Depth];
    fn name(self) -> &'static str {
        match self {
            PositionEncoding::F32 => "f32",
            PositionEncoding::F16 => "f16",
            PositionEncoding::Depth => "depth",
        }
    }
    fn help(self) -> &'static str {
        match self {
            PositionEncoding::F32 => "camera-relative xyz in RGBA32F (16 bytes)",
            PositionEncoding::F16 => "camera-relative xyz in RGBA16F (8 bytes)",
            PositionEncoding::Depth => "view depth in R32F, position rebuilt from the pixel ray (4 bytes)",
        }
    }
}

impl Named for NormalEncoding {
    const ALL: &'static [Self] = &[NormalEncoding::F16, NormalEncoding::F32, NormalEncoding::Oct16];
    fn name(self) -> &'static str {
        match self {
            NormalEncoding::F16 => "f16",
            NormalEncoding::F32 => "f32",
            NormalEncoding::Oct16 => "oct16",
        }
    }
    fn help(self) -> &'static str {
        match self {
            NormalEncoding::F16 => "xyz in RGBA16F (8 bytes)",
            NormalEncoding::F32 => "xyz in RGBA32F (16 bytes)",
            NormalEncoding::Oct16 => "octahedral map in RG16_SNORM (4 bytes)",
        }
    }
}

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, serde::Serialize)]
pub struct GBufferLayout {
    pub position: PositionEncoding,
    pub normal: NormalEncoding,
}

/// The material word: R32_UINT material index (bit 31: no usable normal; all ones: no geometry).
pub const MATERIAL_FORMAT: vk::Format = vk::Format::R32_UINT;

/// How a G-buffer image is used: drawn by the G-buffer pass, read by the compute passes as a storage
/// image, copied out by tests that read the G-buffer back.
pub const GBUFFER_IMAGE: &[FormatUse] = &[FormatUse::ColorAttachment, FormatUse::StorageImage, FormatUse::TransferSrc];

impl GBufferLayout {
    pub fn position_format(&self) -> vk::Format {
        match self.position {
            PositionEncoding::F32 => vk::Format::R32G32B32A32_SFLOAT,
            PositionEncoding::F16 => vk::Format::R16G16B16A16_SFLOAT,
            PositionEncoding::Depth => vk::Format::R32_SFLOAT,
        }
    }

    pub fn normal_format(&self) -> vk::Format {
        match self.normal {
            NormalEncoding::F16 => vk::Format::R16G16B16A16_SFLOAT,
            NormalEncoding::F32 => vk::Format::R32G32B32A32_SFLOAT,
            NormalEncoding::Oct16 => vk::Format::R16G16_SNORM,
        }
    }

    /// What a device needs to hold this layout: each image's format as a G-buffer image, and for
    /// octahedral normals the extended storage formats (the shaders declare `rg16_snorm`).
    pub fn needs(&self) -> Vec<Need> {
        let mut needs = vec![
            Need::Format(self.position_format(), GBUFFER_IMAGE),
            Need::Format(self.normal_format(), GBUFFER_IMAGE),
            Need::Format(MATERIAL_FORMAT, GBUFFER_IMAGE),
        ];
        if self.normal == NormalEncoding::Oct16 {
            needs.push(Need::Feature(Feature::ShaderStorageImageExtendedFormats));
        }
        needs
    }

    /// "depth positions, oct16 normals".
    pub fn describe(&self) -> String {
        format!("{} positions, {} normals", self.position.name(), self.normal.name())
    }

    /// The name of `file`'s shader variant for this layout (`lighting.comp.p2n2`): the macro values
    /// build.rs compiles it with (src/gpu/interface.rs).
    pub fn variant_name(&self, file: &str) -> String {
        crate::gpu::interface::variant_name(file, &self.axes())
    }

    /// The layout's macro values with their letters in variant names (src/gpu/interface.rs).
    pub fn axes(&self) -> [(char, u32); 2] {
        use crate::gpu::interface::{normal_encoding, position_encoding};
        let p = match self.position {
            PositionEncoding::F32 => position_encoding::F32,
            PositionEncoding::F16 => position_encoding::F16,
            PositionEncoding::Depth => position_encoding::DEPTH,
        };
        let n = match self.normal {
            NormalEncoding::F16 => normal_encoding::F16,
            NormalEncoding::F32 => normal_encoding::F32,
            NormalEncoding::Oct16 => normal_encoding::OCT16,
        };
        [('p', p), ('n', n)]
    }

    /// Bytes per pixel of the whole G-buffer, material word and depth included.
    pub fn bytes_per_pixel(&self) -> u64 {
        let (p, n) = texel_bytes(*self);
        p + n + 4 + 4
    }
}

/// Bytes per texel of the (position, normal) images.
pub fn texel_bytes(layout: GBufferLayout) -> (u64, u64) {
    (format_bytes(layout.position_format()), format_bytes(layout.normal_format()))
}

/// The first three f16 or f32 channels of a texel (no allocation: the CPU baseline calls this per pixel).
fn xyz(texel: &[u8], half: bool) -> [f32; 3] {
    std::array::from_fn(|i| {
        if half {
            half::f16::from_le_bytes([texel[2 * i], texel[2 * i + 1]]).to_f32()
        } else {
            f32::from_le_bytes([texel[4 * i], texel[4 * i + 1], texel[4 * i + 2], texel[4 * i + 3]])
        }
    })
}

/// Host decode of one position texel (G-buffer readback, the CPU baseline): xyz, or for
/// [`PositionEncoding::Depth`] the view depth in x (rebuild the position on the pixel's ray).
pub fn decode_position(layout: GBufferLayout, texel: &[u8]) -> [f32; 3] {
    match layout.position {
        PositionEncoding::Depth => [f32::from_le_bytes([texel[0], texel[1], texel[2], texel[3]]), 0.0, 0.0],
        _ => xyz(texel, layout.position == PositionEncoding::F16),
    }
}

/// The camera-relative position of pixel (x, y) of an image `size` from its view depth, computed
/// as decode_position in glsl/lighting_params.glsl computes it (f32, the same operations), so the
/// host sees the positions the lighting pass sees.
pub fn position_from_depth(camera: &CameraParams, size: [u32; 2], x: u32, y: u32, depth: f32) -> [f32; 3] {
    let v = |a: [f32; 4]| Vec3::new(a[0], a[1], a[2]);
    let ndc = (Vec2::new(x as f32, y as f32) + 0.5) / Vec2::new(size[0] as f32, size[1] as f32) * 2.0 - 1.0;
    let projection = Vec2::new(camera.projection[0], camera.projection[1]);
    let xy = if camera.projection[2] > 0.5 { ndc * projection } else { ndc * projection * depth };
    (Mat3::from_cols(v(camera.right), v(camera.up), v(camera.back)) * Vec3::new(xy.x, -xy.y, -depth)).to_array()
}

/// Host decode of one normal texel; mirrors decode_normal in glsl/gbuffer_encoding.glsl.
pub fn decode_normal(layout: GBufferLayout, texel: &[u8]) -> [f32; 3] {
    match layout.normal {
        NormalEncoding::F16 | NormalEncoding::F32 => xyz(texel, layout.normal == NormalEncoding::F16),
        NormalEncoding::Oct16 => {
            let snorm = |b: &[u8]| (i16::from_le_bytes([b[0], b[1]]) as f32 / 32767.0).max(-1.0);
            let (x, y) = (snorm(&texel[0..2]), snorm(&texel[2..4]));
            let mut n = glam::Vec3::new(x, y, 1.0 - x.abs() - y.abs());
            if n.z < 0.0 {
                let (ox, oy) = (n.x, n.y);
                n.x = (1.0 - oy.abs()) * if ox >= 0.0 { 1.0 } else { -1.0 };
                n.y = (1.0 - ox.abs()) * if oy >= 0.0 { 1.0 } else { -1.0 };
            }
            n.normalize().to_array()
        }
    }
}
