//! The lighting equation in f64 — the same formula as glsl/lighting.glsl, term for term:
//!
//!   I = ka·Ia + Σ_i att_i · spot_i · I_li · [ kd·(N·L_i) + ks·spec_i ]      (Phong 1975; OpenGL 1.x)
//!
//! both bracket terms only where N·L_i > 0; spec_i = (N·H)^n (Blinn-Phong) or (V·R)^n, R = 2(L·N)N − L
//! (Phong), only where its base > 0; att_i = 1/(kc + kl·d + kq·d²) or the KHR_lights_punctual window
//! max(min(1 − (d/range)⁴, 1), 0) / max(d², 1e-8); spot_i = cos θ^e inside the cone (0 outside) or the
//! KHR smooth falloff a² with a = clamp((cos θ − cos outer) / max(1e-3, cos inner − cos outer), 0, 1).
//! See the GLSL for the cases where a term is undefined (L = −V, a light at the point).

use crate::options::SpecularModel;
use crate::scene::{Attenuation, Light, LightKind, Material, SpotFalloff};
use glam::DVec3;

pub fn distance_attenuation(attenuation: &Attenuation, d: f64) -> f64 {
    match *attenuation {
        Attenuation::Polynomial { kc, kl, kq } => 1.0 / (kc + kl * d + kq * d * d),
        Attenuation::Khr { range } => {
            let window = match range {
                Some(r) if r > 0.0 => (1.0 - (d / r).powi(4)).clamp(0.0, 1.0),
                _ => 1.0,
            };
            window / (d * d).max(1e-8)
        }
    }
}

/// `l`: unit vector from the surface towards the light.
pub fn spot_attenuation(direction: DVec3, inner: f64, outer: f64, falloff: SpotFalloff, l: DVec3) -> f64 {
    let cos_angle = direction.dot(-l);
    let cos_outer = outer.cos();
    match falloff {
        SpotFalloff::Exponent(e) => {
            if cos_angle < cos_outer {
                0.0
            } else if e == 0.0 {
                1.0
            } else {
                cos_angle.max(0.0).powf(e)
            }
        }
        SpotFalloff::Smooth => {
            let scale = 1.0 / (inner.cos() - cos_outer).max(1e-3);
            let a = ((cos_angle - cos_outer) * scale).clamp(0.0, 1.0);
            a * a
        }
    }
}

pub fn specular_base(model: SpecularModel, n: DVec3, l: DVec3, v: DVec3) -> f64 {
    match model {
        SpecularModel::Phong => v.dot(2.0 * l.dot(n) * n - l),
        SpecularModel::BlinnPhong => {
            let h = l + v;
            let hh = h.dot(h);
            if hh < 1e-12 {
                0.0
            } else {
                n.dot(h / hh.sqrt())
            }
        }
    }
}

/// One light's contribution at point `p` with unit normal `n` and unit view vector `v` (towards the eye).
pub fn light_contribution(light: &Light, m: &Material, model: SpecularModel, p: DVec3, n: DVec3, v: DVec3) -> DVec3 {
    let (l, att) = match light.kind {
        LightKind::Directional => (-light.direction, 1.0),
        LightKind::Point | LightKind::Spot { .. } => {
            let to_light = light.position - p;
            let d = to_light.length();
            if d == 0.0 {
                return DVec3::ZERO;
            }
            let l = to_light / d;
            let mut att = distance_attenuation(&light.attenuation, d);
            if let LightKind::Spot { inner_cone, outer_cone, falloff } = light.kind {
                att *= spot_attenuation(light.direction, inner_cone, outer_cone, falloff, l);
            }
            (l, att)
        }
    };
    let n_dot_l = n.dot(l);
    if n_dot_l <= 0.0 || att <= 0.0 {
        return DVec3::ZERO;
    }
    let mut bracket = m.kd * n_dot_l;
    let base = specular_base(model, n, l, v);
    if base > 0.0 && m.ks.max_element() > 0.0 {
        bracket += m.ks * base.powf(m.shininess);
    }
    att * light.intensity * bracket
}

/// The whole equation at one point: ambient plus every light. `n == 0` means no usable normal
/// (ambient only), as on the GPU.
pub fn shade(lights: &[Light], m: &Material, ambient: DVec3, model: SpecularModel, p: DVec3, n: DVec3, eye: DVec3) -> DVec3 {
    let mut color = m.ka * ambient;
    let to_eye = eye - p;
    let dist = to_eye.length();
    if n == DVec3::ZERO || dist == 0.0 {
        return color;
    }
    let v = to_eye / dist;
    for light in lights {
        color += light_contribution(light, m, model, p, n, v);
    }
    color
}
