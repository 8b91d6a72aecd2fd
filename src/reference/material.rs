//! A material's inputs evaluated at one surface point, in f64: the same equations the GPU's
//! material path draws (see `MaterialInputs` in src/scene/surface.rs):
//!
//! * kd′ = kd × baseColorTexture.rgb × COLOR_0.rgb, and ka′ = ka × the same when `ka_follows_kd`;
//! * ke′ = ke × emissiveTexture.rgb (added as the constant term of the lighting equation);
//! * alpha = baseColorFactor.a × baseColorTexture.a × COLOR_0.a; MASK discards alpha < cutoff;
//! * normal map: N′ = normalize(T·x + B·y + N·z), (x, y, z) = (2·t − 1) × (scale, scale, 1),
//!   B = cross(N, T) × tangent.w.
//!
//! Textures are read by [`super::texture::sample`] at the texture reference's transformed coordinate.

use super::lighting::f64 as eq;
use super::texture::sample;
use crate::scene::surface::{AlphaMode, TextureRef};
use crate::scene::{Material, Scene};
use glam::{DVec2, DVec3, DVec4};

/// The interpolated per-vertex inputs at a surface point: what the rasteriser hands the shader.
/// The default (uv 0, colour 1, no tangent) is `SurfaceVertex::default()`, what the GPU reads on a
/// mesh without surface attributes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfacePoint {
    /// The texture coordinate, read by every texture reference whatever its `tex_coord` set: the
    /// built surfaces carry the same coordinates in both sets.
    pub uv: DVec2,
    /// COLOR_0, linear RGBA.
    pub color: DVec4,
    /// Unit tangent (xyz) and bitangent sign (w); zero where the surface has none.
    pub tangent: DVec4,
}

impl Default for SurfacePoint {
    fn default() -> Self {
        SurfacePoint { uv: DVec2::ZERO, color: DVec4::ONE, tangent: DVec4::ZERO }
    }
}

fn read(scene: &Scene, r: &TextureRef, point: &SurfacePoint) -> DVec4 {
    sample(&scene.textures[r.texture as usize], r.transformed(point.uv))
}

/// baseColorFactor.a × baseColorTexture.a × COLOR_0.a.
pub fn alpha(scene: &Scene, m: &Material, point: &SurfacePoint) -> f64 {
    let texture = m.inputs.base_color.map_or(1.0, |r| read(scene, &r, point).w);
    m.inputs.base_color_factor.w * texture * point.color.w
}

/// Whether a MASK material discards the fragment at `point` (alpha below the cutoff; a NaN alpha
/// is not below it, so it is kept and its colour shows the fault).
pub fn discards(scene: &Scene, m: &Material, point: &SurfacePoint) -> bool {
    match m.inputs.alpha_mode {
        AlphaMode::Mask { cutoff } => alpha(scene, m, point) < cutoff,
        AlphaMode::Opaque | AlphaMode::Blend => false,
    }
}

/// The lighting equation's material at `point`: `base` (the material's factors) with kd, ka and ke
/// multiplied by their textures and the vertex colour.
pub fn shading_material(scene: &Scene, m: &Material, base: &eq::Material, point: &SurfacePoint) -> eq::Material {
    let base_color = m.inputs.base_color.map_or(DVec3::ONE, |r| read(scene, &r, point).truncate()) * point.color.truncate();
    let emission = m.inputs.emissive.map_or(DVec3::ONE, |r| read(scene, &r, point).truncate());
    eq::Material {
        kd: base.kd * base_color,
        ka: if m.inputs.ka_follows_kd { base.ka * base_color } else { base.ka },
        ke: base.ke * emission,
        ..*base
    }
}

/// The shading normal at `point`: `n` (unit, facing the viewer) perturbed by the material's normal
/// map, or `n` itself without one.
pub fn shading_normal(scene: &Scene, m: &Material, n: DVec3, point: &SurfacePoint) -> DVec3 {
    let Some((r, scale)) = m.inputs.normal else { return n };
    let t = read(scene, &r, point).truncate();
    let c = (2.0 * t - DVec3::ONE) * DVec3::new(scale, scale, 1.0);
    let tangent = point.tangent.truncate();
    let bitangent = n.cross(tangent) * point.tangent.w;
    (tangent * c.x + bitangent * c.y + n * c.z).normalize()
}
