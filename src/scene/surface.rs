//! What a material carries beyond its Phong factors: textures (with their samplers and texture
//! transforms), vertex colours, emission, alpha and normal maps — and the per-vertex attributes
//! (texture coordinates, COLOR_0, tangents) they read. A scene whose materials use none of them has
//! no [`SurfaceVertex`]es and no [`Texture`]s, and draws with the untextured pipelines.

use glam::{DMat3, DVec2, DVec4};

/// Per-vertex inputs of textured or vertex-coloured scenes, parallel to `Scene::vertices` (std430 /
/// vertex-input layout: 48 bytes, tightly packed).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct SurfaceVertex {
    /// TEXCOORD_0 and TEXCOORD_1 (0 where the primitive has none).
    pub uv: [[f32; 2]; 2],
    /// COLOR_0 as linear RGBA (1 where the primitive has none).
    pub color: [f32; 4],
    /// World-space unit tangent (xyz) and bitangent sign (w) for normal maps: the primitive's
    /// TANGENT, or MikkTSpace's where it has none; 0 where no normal map needs it.
    pub tangent: [f32; 4],
}

impl Default for SurfaceVertex {
    fn default() -> Self {
        SurfaceVertex { uv: [[0.0; 2]; 2], color: [1.0; 4], tangent: [0.0; 4] }
    }
}

/// How a texture's texels are to be read: glTF's colour textures (base colour, emissive) are sRGB
/// encoded, data textures (normal maps) linear.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ColorSpace {
    Srgb,
    Linear,
}

/// glTF sampler wrap modes (OpenGL's REPEAT, MIRRORED_REPEAT, CLAMP_TO_EDGE).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Wrap {
    Repeat,
    MirroredRepeat,
    ClampToEdge,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Filter {
    Nearest,
    Linear,
}

/// A glTF sampler. glTF leaves filters without a value to the implementation: illume then uses
/// linear magnification and trilinear minification.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Sampler {
    pub wrap_s: Wrap,
    pub wrap_t: Wrap,
    pub mag: Filter,
    pub min: Filter,
    /// Between mip levels: None for a minification filter without mipmaps (NEAREST, LINEAR).
    pub mipmap: Option<Filter>,
}

impl Default for Sampler {
    fn default() -> Self {
        Sampler {
            wrap_s: Wrap::Repeat,
            wrap_t: Wrap::Repeat,
            mag: Filter::Linear,
            min: Filter::Linear,
            mipmap: Some(Filter::Linear),
        }
    }
}

/// A decoded texture image with the sampler it is read through.
#[derive(Clone, Debug, PartialEq)]
pub struct Texture {
    /// For messages: "texture 3 `wood`".
    pub name: String,
    pub width: u32,
    pub height: u32,
    /// RGBA8 texels, rows from the top (glTF's uv (0, 0) is the image's top-left corner).
    pub pixels: Vec<u8>,
    pub color_space: ColorSpace,
    pub sampler: Sampler,
}

/// A material's use of a texture.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TextureRef {
    /// Index into `Scene::textures`.
    pub texture: u32,
    /// Which TEXCOORD_n set (0 or 1).
    pub tex_coord: u32,
    /// KHR_texture_transform as a matrix: uv' = M · (u, v, 1) (identity without the extension).
    pub transform: DMat3,
}

impl TextureRef {
    pub fn new(texture: u32) -> Self {
        TextureRef { texture, tex_coord: 0, transform: DMat3::IDENTITY }
    }

    /// The texture coordinate the sampler reads for the vertex attribute `uv`.
    pub fn transformed(&self, uv: DVec2) -> DVec2 {
        self.transform.transform_point2(uv)
    }
}

/// glTF `alphaMode` (alpha = baseColorFactor.a × baseColorTexture.a × COLOR_0.a).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum AlphaMode {
    Opaque,
    /// Fragments with alpha below the cutoff are discarded, in every shading method.
    Mask {
        cutoff: f64,
    },
    /// Blended over the opaque image ("over", straight alpha) by a forward pass after it, mesh by
    /// mesh from back to front.
    Blend,
}

/// The inputs of a material beyond its factors. The default (no textures, opaque, no vertex colours)
/// is what the untextured pipelines draw.
#[derive(Clone, Debug, PartialEq)]
pub struct MaterialInputs {
    /// baseColorFactor (rgb is kd's source; a is alpha).
    pub base_color_factor: DVec4,
    /// baseColorTexture: multiplies kd, and ka when `ka_follows_kd`.
    pub base_color: Option<TextureRef>,
    /// Whether ka is the base colour too (no `ka` extra), so that the texture multiplies it as well.
    pub ka_follows_kd: bool,
    /// emissiveTexture: multiplies the material's emissive term.
    pub emissive: Option<TextureRef>,
    /// normalTexture with its `scale`.
    pub normal: Option<(TextureRef, f64)>,
    pub alpha_mode: AlphaMode,
}

impl Default for MaterialInputs {
    fn default() -> Self {
        MaterialInputs {
            base_color_factor: DVec4::ONE,
            base_color: None,
            ka_follows_kd: true,
            emissive: None,
            normal: None,
            alpha_mode: AlphaMode::Opaque,
        }
    }
}

impl MaterialInputs {
    /// Whether the material reads any texture (base colour, emissive, normal map).
    pub fn has_textures(&self) -> bool {
        self.base_color.is_some() || self.emissive.is_some() || self.normal.is_some()
    }

    /// Whether drawing the material needs the per-vertex [`SurfaceVertex`] inputs and textures.
    pub fn needs_surface_inputs(&self) -> bool {
        self.has_textures() || matches!(self.alpha_mode, AlphaMode::Mask { .. } | AlphaMode::Blend)
    }
}
