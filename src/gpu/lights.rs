//! The lights of one frame as the shaders read them: camera-relative, ordered by kind, each with
//! the radius beyond which culling may drop it.

use super::interface::{attenuation, falloff, light_kind};
use super::types::{v4, GpuLight};
use crate::scene::{Attenuation, LightKind, Scene, SpotFalloff};
use glam::DVec3;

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
    if reach.is_nan() || reach <= 0.0 {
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

/// Converts the scene's lights for one view: positions become camera-relative (computed in f64, so a
/// scene far from the origin keeps its precision).
///
/// Point and spot lights are culled beyond the radius where they add less than CULL_THRESHOLD / n,
/// n = the number of point and spot lights: then even if all n were dropped at one pixel, the sum
/// dropped stays under CULL_THRESHOLD (4225 dim lights, each under 0.5/255, would otherwise drop half
/// the image; the stability suite's "very many and very bright lights" case). A light with a KHR range is culled at its range where that is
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
                LightKind::Point => (light_kind::POINT, [0.0; 4], falloff::SMOOTH),
                LightKind::Spot { inner_cone, outer_cone, falloff } => {
                    let (f, exponent) = match falloff {
                        SpotFalloff::Smooth => (falloff::SMOOTH, 0.0),
                        SpotFalloff::Exponent(e) => (falloff::EXPONENT, e as f32),
                    };
                    (light_kind::SPOT, [outer_cone.cos() as f32, inner_cone.cos() as f32, exponent, 0.0], f)
                }
                LightKind::Directional => (light_kind::DIRECTIONAL, [0.0; 4], falloff::SMOOTH),
            };
            let radius = cull_radius(l, brdf, threshold);
            let (att_form, atten, range) = match l.attenuation {
                Attenuation::Khr { range } => (attenuation::KHR, [0.0, 0.0, 0.0, radius], range.unwrap_or(0.0) as f32),
                Attenuation::Polynomial { kc, kl, kq } => {
                    (attenuation::POLYNOMIAL, [kc as f32, kl as f32, kq as f32, radius], 0.0)
                }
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
        (light_kind::DIRECTIONAL, _) => 0,
        (light_kind::POINT, _) => 1,
        (_, falloff::SMOOTH) => 2,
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
