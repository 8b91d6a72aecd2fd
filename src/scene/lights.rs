//! KHR_lights_punctual lights, with our attenuation and spot-exponent extras.

use super::conventions::{extras_object, label, non_negative, non_negative_array};
use super::{Attenuation, Light, LightKind, SpotFalloff};
use glam::{DMat3, DMat4, DVec3};
use gltf::khr_lights_punctual::Kind;
use std::f64::consts::FRAC_PI_2;

/// Cone angles arrive as f32, and π/2 rounded to f32 is slightly above π/2 in f64; this much slack
/// keeps a file that says "outerConeAngle": 1.5707963 legal (the value is then clamped to π/2).
const ANGLE_SLACK: f64 = 1e-6;

/// Converts the light attached to a node whose world matrix is `world`. Only the node's translation
/// and rotation matter: scale changes neither range, intensity nor cone angles.
pub(crate) fn convert(
    light: &gltf::khr_lights_punctual::Light<'_>,
    node: &gltf::Node<'_>,
    world: &DMat4,
) -> Result<Light, String> {
    let name = light.name().or(node.name());
    let owner = label("light", light.index(), name);
    let color = DVec3::from(light.color().map(f64::from));
    if !color.is_finite() || color.min_element() < 0.0 {
        return Err(format!("{owner}: color must be finite and >= 0"));
    }
    let intensity = f64::from(light.intensity());
    if !intensity.is_finite() {
        return Err(format!("{owner}: intensity is not finite"));
    }
    if intensity < 0.0 {
        return Err(format!("{owner}: intensity is negative"));
    }

    let extras = extras_object(light.extras(), &owner)?;
    let attenuation = match non_negative_array::<3>(extras.as_ref(), "attenuation", &owner)? {
        Some([kc, kl, kq]) if kc + kl + kq > 0.0 => Attenuation::Polynomial { kc, kl, kq },
        Some(_) => return Err(format!("{owner}: extras.attenuation [kc, kl, kq] must not be all zero")),
        None => match light.range().map(f64::from) {
            Some(r) if !(r.is_finite() && r > 0.0) => return Err(format!("{owner}: range must be finite and > 0")),
            range => Attenuation::Khr { range },
        },
    };
    let exponent = non_negative(extras.as_ref(), "spotExponent", &owner)?;

    let kind = match light.kind() {
        Kind::Point => LightKind::Point,
        Kind::Directional => LightKind::Directional,
        Kind::Spot { inner_cone_angle, outer_cone_angle } => {
            let (inner, outer) = (f64::from(inner_cone_angle), f64::from(outer_cone_angle));
            if !(0.0 <= inner && inner <= outer && outer <= FRAC_PI_2 + ANGLE_SLACK) {
                return Err(format!("{owner}: cone angles must satisfy 0 <= inner ({inner}) <= outer ({outer}) <= pi/2"));
            }
            let falloff = exponent.map_or(SpotFalloff::Smooth, SpotFalloff::Exponent);
            LightKind::Spot { inner_cone: inner.min(FRAC_PI_2), outer_cone: outer.min(FRAC_PI_2), falloff }
        }
    };

    let direction = (DMat3::from_mat4(*world) * DVec3::NEG_Z).normalize_or_zero();
    if direction == DVec3::ZERO && kind != LightKind::Point {
        return Err(format!("{owner}: direction is undefined (the node's transform has zero scale)"));
    }
    Ok(Light {
        name: name.map(String::from),
        kind,
        position: world.w_axis.truncate(),
        // A point light has no direction; keep a unit vector anyway so every light passes validation.
        direction: if direction == DVec3::ZERO { DVec3::NEG_Z } else { direction },
        intensity: color * intensity,
        attenuation,
    })
}
