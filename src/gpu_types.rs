//! Host mirrors of the GPU's std430 structs (glsl/lighting.glsl) and push constants. Every struct is
//! made of vec4-sized fields so std430 and `#[repr(C)]` agree with no hidden padding; the tests in
//! this file pin the sizes the shaders declare.

use crate::scene::{Attenuation, LightKind, Material, Scene, SpotFalloff};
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

/// `struct Material` in lighting.glsl: 48 bytes.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, bytemuck::Pod, bytemuck::Zeroable)]
pub struct GpuMaterial {
    pub ka: [f32; 4],
    pub kd: [f32; 4],
    pub ks: [f32; 4],
}

fn v4(v: DVec3, w: f32) -> [f32; 4] {
    [v.x as f32, v.y as f32, v.z as f32, w]
}

impl GpuMaterial {
    pub fn new(m: &Material) -> Self {
        GpuMaterial { ka: v4(m.ka, if m.two_sided { 1.0 } else { 0.0 }), kd: v4(m.kd, 0.0), ks: v4(m.ks, m.shininess as f32) }
    }
}

/// Converts the scene's lights for one view: positions become camera-relative (computed in f64, so a
/// scene far from the origin keeps its precision).
pub fn lights_for_view(scene: &Scene, eye: DVec3) -> Vec<GpuLight> {
    scene
        .lights
        .iter()
        .map(|l| {
            let (kind, spot, falloff) = match l.kind {
                LightKind::Point => (0, [0.0; 4], 0),
                LightKind::Spot { inner_cone, outer_cone, falloff } => {
                    let (f, exponent) = match falloff {
                        SpotFalloff::Smooth => (0, 0.0),
                        SpotFalloff::Exponent(e) => (1, e as f32),
                    };
                    (1, [outer_cone.cos() as f32, inner_cone.cos() as f32, exponent, 0.0], f)
                }
                LightKind::Directional => (2, [0.0; 4], 0),
            };
            let (att_form, atten, range) = match l.attenuation {
                Attenuation::Khr { range } => (0, [0.0; 4], range.unwrap_or(0.0) as f32),
                Attenuation::Polynomial { kc, kl, kq } => (1, [kc as f32, kl as f32, kq as f32, 0.0], 0.0),
            };
            GpuLight {
                position: v4(l.position - eye, 0.0),
                direction: v4(l.direction, range),
                intensity: v4(l.intensity, 0.0),
                spot,
                atten,
                kind: [kind, att_form, falloff, 0],
            }
        })
        .collect()
}

/// Push constants of the lighting pass (`Params` in lighting.comp): 48 bytes.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, bytemuck::Pod, bytemuck::Zeroable)]
pub struct LightingParams {
    pub ambient: [f32; 4],
    pub background: [f32; 4],
    pub size: [u32; 4],
}

/// Push constants of the G-buffer pass (`Frame` in gbuffer.vert): 80 bytes.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, bytemuck::Pod, bytemuck::Zeroable)]
pub struct GBufferParams {
    pub view_proj: [f32; 16],
    pub eye: [f32; 4],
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

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn sizes_match_the_shaders() {
        assert_eq!(std::mem::size_of::<GpuLight>(), 96);
        assert_eq!(std::mem::size_of::<GpuMaterial>(), 48);
        assert_eq!(std::mem::size_of::<LightingParams>(), 48);
        assert_eq!(std::mem::size_of::<GBufferParams>(), 80);
        assert_eq!(std::mem::size_of::<RasterParams>(), 112);
        assert_eq!(std::mem::size_of::<SurfaceParams>(), 48);
        assert_eq!(std::mem::size_of::<crate::scene::Vertex>(), 28);
    }
}
