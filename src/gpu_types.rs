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

/// A DVec3 as a std430 vec4 with `w`.
pub(crate) fn v4(v: DVec3, w: f32) -> [f32; 4] {
    [v.x as f32, v.y as f32, v.z as f32, w]
}

impl GpuMaterial {
    pub fn new(m: &Material) -> Self {
        GpuMaterial { ka: v4(m.ka, if m.two_sided { 1.0 } else { 0.0 }), kd: v4(m.kd, 0.0), ks: v4(m.ks, m.shininess as f32) }
    }
}

/// Below this total a light is treated as out of reach: half an 8-bit quantisation step. It bounds
/// the sum of everything culling drops at a pixel, so it is shared out among the lights that are
/// culled by it (see [`lights_for_view`]).
pub const CULL_THRESHOLD: f64 = 0.5 / 255.0;

/// The distance beyond which `light` adds less than `threshold` to any channel of any pixel:
/// with I = the light's brightest channel and B = the largest kd + ks channel over the scene's
/// materials (N·L ≤ 1 and spec ≤ 1 bound the bracket by B), the contribution is at most
/// I·B·att(d), so the radius solves att(r) = threshold / (I·B). KHR lights with a range use
/// min(range, that radius). Returns 0 for "unbounded" (polynomial attenuation with kl = kq = 0) and
/// the smallest positive f32 for a light too weak to ever reach the threshold.
pub fn cull_radius(light: &crate::scene::Light, max_brdf: f64, threshold: f64) -> f32 {
    let reach = light.intensity.max_element() * max_brdf / threshold;
    if !(reach > 0.0) {
        return f32::MIN_POSITIVE;
    }
    let r = match light.attenuation {
        Attenuation::Khr { range } => {
            let r = reach.sqrt();
            range.map_or(r, |range| r.min(range))
        }
        Attenuation::Polynomial { kc, kl, kq } => {
            if kc >= reach {
                return f32::MIN_POSITIVE;
            }
            if kq > 0.0 {
                // kq·d² + kl·d + kc − reach = 0, the positive root.
                (-kl + (kl * kl - 4.0 * kq * (kc - reach)).sqrt()) / (2.0 * kq)
            } else if kl > 0.0 {
                (reach - kc) / kl
            } else {
                return 0.0;
            }
        }
    };
    (r as f32).max(f32::MIN_POSITIVE)
}

/// The largest kd + ks channel over all materials (bounds the bracket of the lighting equation).
pub fn max_brdf(scene: &Scene) -> f64 {
    scene.materials.iter().map(|m| (m.kd + m.ks).max_element()).fold(0.0, f64::max)
}

/// Which features the scene's lights use: the specialisation constants SCENE_HAS_* of lighting.glsl.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default, serde::Serialize)]
pub struct SceneFeatures {
    pub directional: bool,
    pub point: bool,
    pub smooth_spot: bool,
    pub exponent_spot: bool,
    pub polynomial: bool,
    pub khr: bool,
}

impl SceneFeatures {
    pub fn of(scene: &Scene) -> Self {
        let mut f = SceneFeatures::default();
        for l in &scene.lights {
            match l.kind {
                LightKind::Directional => f.directional = true,
                LightKind::Point => f.point = true,
                LightKind::Spot { falloff: SpotFalloff::Smooth, .. } => f.smooth_spot = true,
                LightKind::Spot { falloff: SpotFalloff::Exponent(_), .. } => f.exponent_spot = true,
            }
            if !matches!(l.kind, LightKind::Directional) {
                match l.attenuation {
                    Attenuation::Khr { .. } => f.khr = true,
                    Attenuation::Polynomial { .. } => f.polynomial = true,
                }
            }
        }
        f
    }

    /// Every feature on: one pipeline that handles any scene.
    pub fn all() -> Self {
        SceneFeatures { directional: true, point: true, smooth_spot: true, exponent_spot: true, polynomial: true, khr: true }
    }

    pub fn spot(&self) -> bool {
        self.smooth_spot || self.exponent_spot
    }

    /// (constant_id, value) pairs for constant_ids 1–3 and 11–14.
    pub fn spec_constants(&self) -> [(u32, u32); 7] {
        let b = |on: bool| on as u32;
        [
            (1, b(self.spot())),
            (2, b(self.polynomial)),
            (3, b(self.khr)),
            (11, b(self.directional)),
            (12, b(self.point)),
            (13, b(self.smooth_spot)),
            (14, b(self.exponent_spot)),
        ]
    }
}

/// Specialisation constants 0–3 and 11–14 shared by every pipeline that includes lighting.glsl.
pub fn spec_constants(specular: crate::options::SpecularModel, features: SceneFeatures) -> [(u32, u32); 8] {
    let [a, b, c, d, e, f, g] = features.spec_constants();
    [(0, specular as u32), a, b, c, d, e, f, g]
}

/// Converts the scene's lights for one view: positions become camera-relative (computed in f64, so a
/// scene far from the origin keeps its precision).
///
/// Point and spot lights are culled beyond the radius where they add less than CULL_THRESHOLD / n,
/// n = the number of point and spot lights: then even if all n were dropped at one pixel, the sum
/// dropped stays under CULL_THRESHOLD (4225 dim lights, each under 0.5/255, would otherwise drop half
/// the image; stability case 10). A light with a KHR range is culled at its range where that is
/// nearer (exactly: it adds 0 beyond it).
pub fn lights_for_view(scene: &Scene, eye: DVec3) -> Vec<GpuLight> {
    let brdf = max_brdf(scene);
    let local = scene.lights.iter().filter(|l| !matches!(l.kind, LightKind::Directional)).count();
    let threshold = CULL_THRESHOLD / local.max(1) as f64;
    let mut lights = scene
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
            let radius = cull_radius(l, brdf, threshold);
            let (att_form, atten, range) = match l.attenuation {
                Attenuation::Khr { range } => (0, [0.0, 0.0, 0.0, radius], range.unwrap_or(0.0) as f32),
                Attenuation::Polynomial { kc, kl, kq } => (1, [kc as f32, kl as f32, kq as f32, radius], 0.0),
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
        .collect::<Vec<_>>();
    // Directional lights first, then point lights, spot lights with the smooth falloff, spot lights
    // with the exponent falloff (a stable sort: scene order within a class), so that a pipeline
    // specialised to a few lights knows each one's kind (lighting.comp).
    lights.sort_by_key(light_class);
    lights
}

/// 0 directional, 1 point, 2 smooth spot, 3 exponent spot: the order of [`lights_for_view`].
fn light_class(l: &GpuLight) -> usize {
    match (l.kind[0], l.kind[2]) {
        (2, _) => 0,
        (0, _) => 1,
        (_, 0) => 2,
        _ => 3,
    }
}

/// How many of `lights` are directional, point, smooth-spot and exponent-spot lights.
pub fn kind_counts(lights: &[GpuLight]) -> [u32; 4] {
    let mut counts = [0; 4];
    for l in lights {
        counts[light_class(l)] += 1;
    }
    counts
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
    /// The camera for depth-only positions: rotation columns and projection (see lighting.comp).
    pub camera: CameraParams,
}

/// The camera's axes and projection scale, for rebuilding positions from view depth: 64 bytes.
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

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn sizes_match_the_shaders() {
        assert_eq!(std::mem::size_of::<GpuLight>(), 96);
        assert_eq!(std::mem::size_of::<GpuMaterial>(), 48);
        assert_eq!(std::mem::size_of::<LightingParams>(), 128);
        assert_eq!(std::mem::size_of::<GBufferParams>(), 96);
        assert_eq!(std::mem::size_of::<RasterParams>(), 112);
        assert_eq!(std::mem::size_of::<SurfaceParams>(), 48);
        assert_eq!(std::mem::size_of::<crate::scene::Vertex>(), 28);
    }
}
