//! Host mirrors of the structs the shaders read: the std430 `Light` and `Material` of
//! glsl/lighting.glsl and every pass's push constants. Every struct is made of vec4-sized fields so
//! std430 and `#[repr(C)]` agree with no hidden padding; tests/shader_interface.rs checks each one
//! member by member (name, offset, size) against the shaders' reflection.

use crate::gpu::interface::NO_TEXTURE;
use crate::scene::{AlphaMode, Material, TextureRef};
use glam::DVec3;

/// `struct Light` in lighting.glsl: 96 bytes.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, bytemuck::Pod, bytemuck::Zeroable)]
pub struct GpuLight {
    pub position: [f32; 4],
    pub direction: [f32; 4],
    pub intensity: [f32; 4],
    pub spot: [f32; 4],
    pub atten: [f32; 4],
    pub kind: [u32; 4],
}

/// `struct Material` in lighting.glsl: 64 bytes.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, bytemuck::Pod, bytemuck::Zeroable)]
pub struct GpuMaterial {
    pub ka: [f32; 4],
    pub kd: [f32; 4],
    pub ks: [f32; 4],
    pub ke: [f32; 4],
}

/// A DVec3 as a std430 vec4 with `w`.
pub(crate) fn v4(v: DVec3, w: f32) -> [f32; 4] {
    [v.x as f32, v.y as f32, v.z as f32, w]
}

impl GpuMaterial {
    pub fn new(m: &Material) -> Self {
        let flag = |on: bool| if on { 1.0 } else { 0.0 };
        GpuMaterial {
            ka: v4(m.ka, flag(m.two_sided)),
            kd: v4(m.kd, flag(m.inputs.ka_follows_kd)),
            ks: v4(m.ks, m.shininess as f32),
            ke: v4(m.emissive, 0.0),
        }
    }
}

/// `struct TextureSlot` in material_inputs.glsl: 48 bytes.
#[repr(C)]
#[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
pub struct GpuTextureSlot {
    /// The transform's first row (u'), and in w a normal map's scale.
    pub s: [f32; 4],
    /// Its second row (v').
    pub t: [f32; 4],
    /// The texture (or NO_TEXTURE) and the TEXCOORD set.
    pub which: [u32; 4],
}

impl GpuTextureSlot {
    pub fn new(texture: Option<&TextureRef>, scale: f64) -> Self {
        match texture {
            None => GpuTextureSlot { s: [1.0, 0.0, 0.0, 1.0], t: [0.0, 1.0, 0.0, 0.0], which: [NO_TEXTURE, 0, 0, 0] },
            Some(r) => {
                // glam's DMat3 is column-major: row i is (x_axis[i], y_axis[i], z_axis[i]).
                let m = r.transform;
                let row = |i: usize| [m.x_axis[i] as f32, m.y_axis[i] as f32, m.z_axis[i] as f32];
                let [s0, s1, s2] = row(0);
                let [t0, t1, t2] = row(1);
                GpuTextureSlot { s: [s0, s1, s2, scale as f32], t: [t0, t1, t2, 0.0], which: [r.texture, r.tex_coord, 0, 0] }
            }
        }
    }
}

/// `struct MaterialInputs` in material_inputs.glsl: 160 bytes.
#[repr(C)]
#[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
pub struct GpuMaterialInputs {
    pub base: GpuTextureSlot,
    pub emissive: GpuTextureSlot,
    pub normal: GpuTextureSlot,
    /// baseColorFactor.a, and the MASK cutoff (−1: nothing is cut out).
    pub alpha: [f32; 4],
}

impl GpuMaterialInputs {
    pub fn new(m: &Material) -> Self {
        let i = &m.inputs;
        let cutoff = match i.alpha_mode {
            AlphaMode::Mask { cutoff } => cutoff as f32,
            AlphaMode::Opaque | AlphaMode::Blend => -1.0,
        };
        GpuMaterialInputs {
            base: GpuTextureSlot::new(i.base_color.as_ref(), 1.0),
            emissive: GpuTextureSlot::new(i.emissive.as_ref(), 1.0),
            normal: GpuTextureSlot::new(i.normal.as_ref().map(|(r, _)| r), i.normal.as_ref().map_or(1.0, |(_, s)| *s)),
            alpha: [i.base_color_factor.w as f32, cutoff, 0.0, 0.0],
        }
    }
}

/// Push constants of the lighting pass (`Params` in lighting.comp): 128 bytes, the most every
/// Vulkan device must allow.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, bytemuck::Pod, bytemuck::Zeroable)]
pub struct LightingParams {
    pub ambient: [f32; 4],
    pub background: [f32; 4],
    /// Image width and height, tiles per row of the lit rectangle, the rectangle's origin x | y << 16.
    pub size: [u32; 4],
    /// Directional, point and spot light counts (the light buffer's order), and the tile lists'
    /// capacity (entries per tile; see passes::tile_culling).
    pub counts: [u32; 4],
    /// The camera, for depth-only positions: [`CameraParams`]' four vectors.
    pub right: [f32; 4],
    pub up: [f32; 4],
    pub back: [f32; 4],
    /// [`CameraParams::projection`]'s x, y, z.
    pub projection: [f32; 3],
    /// The dispatch's first workgroup in the whole grid, x | y << RECT_ORIGIN_SHIFT
    /// (vulkan::pipeline::DispatchPiece).
    pub first_group: u32,
}

/// The camera's axes and projection scale, for rebuilding positions from view depth (the last four
/// members of `Params` in glsl/lighting_params.glsl).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, bytemuck::Pod, bytemuck::Zeroable)]
pub struct CameraParams {
    pub right: [f32; 4],
    pub up: [f32; 4],
    pub back: [f32; 4],
    /// x, y: tan(½ fov)·aspect, tan(½ fov) — or xmag, ymag when z = 1 (orthographic).
    pub projection: [f32; 4],
}

impl CameraParams {
    pub fn new(view: &crate::camera::View) -> Self {
        let m = view.camera_to_world;
        let col = |v: glam::DVec4| [v.x as f32, v.y as f32, v.z as f32, 0.0];
        let projection = match view.projection {
            crate::scene::Projection::Perspective { yfov, .. } => {
                let t = (yfov / 2.0).tan();
                [(t * view.aspect()) as f32, t as f32, 0.0, 0.0]
            }
            crate::scene::Projection::Orthographic { ymag, .. } => [(ymag * view.aspect()) as f32, ymag as f32, 1.0, 0.0],
        };
        CameraParams { right: col(m.x_axis), up: col(m.y_axis), back: col(m.z_axis), projection }
    }
}

/// Push constants of the G-buffer pass (`Frame` in gbuffer.vert/.frag): 96 bytes.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, bytemuck::Pod, bytemuck::Zeroable)]
pub struct GBufferParams {
    pub view_proj: [f32; 16],
    pub eye: [f32; 4],
    /// The camera's unit viewing direction (depth-only position encoding).
    pub forward: [f32; 4],
}

/// Push constants of the colour raster pass (`Frame` in raster_color.*): 112 bytes.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, bytemuck::Pod, bytemuck::Zeroable)]
pub struct RasterParams {
    pub view_proj: [f32; 16],
    pub eye: [f32; 4],
    pub ambient: [f32; 4],
    /// y: light count.
    pub counts: [u32; 4],
}

/// Push constants of the surface lighting pass (`Params` in surface_lighting.comp): 48 bytes.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, bytemuck::Pod, bytemuck::Zeroable)]
pub struct SurfaceParams {
    pub eye: [f32; 4],
    pub ambient: [f32; 4],
    /// x: elements (vertices or triangles), y: light count.
    pub counts: [u32; 4],
}

/// Push constants of the blend composite pass (`Params` in blend_composite.comp): 8 bytes.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, bytemuck::Pod, bytemuck::Zeroable)]
pub struct CompositeParams {
    /// The dispatch piece's first workgroup (x, y).
    pub first_group: [u32; 2],
}

/// A struct's fields as (name, offset, bytes), for comparing with the shaders' reflection
/// (tests/shader_interface.rs).
#[macro_export]
macro_rules! fields {
    ($t:ty { $($f:ident),* $(,)? }) => {
        vec![$((stringify!($f), std::mem::offset_of!($t, $f), $crate::gpu::types::field_size(|s: &$t| &s.$f))),*]
    };
}

/// The size of the field `field` picks (for [`fields!`]).
pub fn field_size<T, F>(_field: fn(&T) -> &F) -> usize {
    std::mem::size_of::<F>()
}
