//! The lighting equation on the CPU — the same formula as glsl/lighting.glsl, term for term:
//!
//!   I = ke + ka·Ia + Σ_i att_i · spot_i · I_li · [ kd·(N·L_i) + ks·spec_i ]      (Phong 1975; OpenGL 1.x)
//!
//! both bracket terms only where N·L_i > 0; spec_i = (N·H)^n (Blinn-Phong) or (V·R)^n, R = 2(L·N)N − L
//! (Phong), only where its base > 0; att_i = 1/(kc + kl·d + kq·d²) or the KHR_lights_punctual window
//! max(min(1 − (d/range)⁴, 1), 0) / max(d², 1e-8); spot_i = cos θ^e inside the cone (0 outside) or the
//! KHR smooth falloff a² with a = clamp((cos θ − cos outer) / max(1e-3, cos inner − cos outer), 0, 1).
//! See the GLSL for the cases where a term is undefined (L = −V, a light at the point) and for the
//! robustness guards (NaN contributions dropped, sums clamped to the largest f32, pow's base clamped
//! to ≤ 1, specular only above N·L = 1e-4, zero spot direction), mirrored here term for term.
//!
//! Written once, instantiated twice by a macro: [`f64`] is the reference every GPU image is measured
//! against (the truth renderer); [`f32`] is the CPU baseline of the benchmarks. Lights and materials
//! are converted once into the precision's own structs, positions relative to a chosen origin (the
//! eye, for camera-relative shading as on the GPU).

macro_rules! lighting_equation {
    ($real:ident, $vec:ident) => {
        use crate::options::SpecularModel;
        use crate::scene::{self, SpotFalloff};
        use glam::{$vec, DVec3 as SceneVec};

        fn v(d: SceneVec) -> $vec {
            $vec::new(d.x as $real, d.y as $real, d.z as $real)
        }

        #[derive(Clone, Copy, Debug, PartialEq)]
        pub enum Kind {
            Point,
            /// cos(outer), cos(inner), exponent (None = KHR smooth falloff).
            Spot {
                cos_outer: $real,
                cos_inner: $real,
                exponent: Option<$real>,
            },
            Directional,
        }

        #[derive(Clone, Copy, Debug, PartialEq)]
        pub enum Attenuation {
            Khr { range: Option<$real> },
            Polynomial { kc: $real, kl: $real, kq: $real },
        }

        /// A light in this precision. `direction` is the unit direction the light travels.
        #[derive(Clone, Copy, Debug, PartialEq)]
        pub struct Light {
            pub kind: Kind,
            pub position: $vec,
            pub direction: $vec,
            pub intensity: $vec,
            pub attenuation: Attenuation,
        }

        impl Light {
            /// The scene light with its position relative to `origin`.
            pub fn camera_relative(l: &scene::Light, origin: SceneVec) -> Self {
                let kind = match l.kind {
                    scene::LightKind::Point => Kind::Point,
                    scene::LightKind::Directional => Kind::Directional,
                    scene::LightKind::Spot { inner_cone, outer_cone, falloff } => Kind::Spot {
                        cos_outer: outer_cone.cos() as $real,
                        cos_inner: inner_cone.cos() as $real,
                        exponent: match falloff {
                            SpotFalloff::Smooth => None,
                            SpotFalloff::Exponent(e) => Some(e as $real),
                        },
                    },
                };
                let attenuation = match l.attenuation {
                    scene::Attenuation::Khr { range } => Attenuation::Khr { range: range.map(|r| r as $real) },
                    scene::Attenuation::Polynomial { kc, kl, kq } => {
                        Attenuation::Polynomial { kc: kc as $real, kl: kl as $real, kq: kq as $real }
                    }
                };
                Light {
                    kind,
                    position: v(l.position - origin),
                    direction: v(l.direction),
                    intensity: v(l.intensity),
                    attenuation,
                }
            }
        }

        #[derive(Clone, Copy, Debug, PartialEq)]
        pub struct Material {
            /// The emitted radiance, added as a constant term.
            pub ke: $vec,
            pub ka: $vec,
            pub kd: $vec,
            pub ks: $vec,
            pub shininess: $real,
        }

        impl From<&scene::Material> for Material {
            fn from(m: &scene::Material) -> Self {
                Material { ke: v(m.emissive), ka: v(m.ka), kd: v(m.kd), ks: v(m.ks), shininess: m.shininess as $real }
            }
        }

        // Robustness guards, as in glsl/lighting.glsl (each measured by a case of crates/lab/src/stability/).

        /// The largest finite f32: the pixel's sum is clamped to it (overflow, infinite parameters).
        pub const COLOR_MAX: $real = f32::MAX as $real;
        /// The specular term needs N·L above this (rounding of N·L ≈ 0 must not switch it on).
        pub const SPECULAR_HORIZON: $real = 1e-4;

        /// NaN → 0, then clamp to [0, COLOR_MAX]: what every shader writes.
        pub fn sanitize(c: $vec) -> $vec {
            let f = |x: $real| if x.is_nan() { 0.0 } else { x.clamp(0.0, COLOR_MAX) };
            $vec::new(f(c.x), f(c.y), f(c.z))
        }

        /// pow for the equation's cosines: base clamped to ≤ 1; a base of 1 gives 1 for any exponent.
        pub fn cos_pow(c: $real, e: $real) -> $real {
            let x = c.min(1.0);
            if x >= 1.0 {
                1.0
            } else {
                x.powf(e)
            }
        }

        pub fn distance_attenuation(attenuation: &Attenuation, d: $real) -> $real {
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
        pub fn spot_attenuation(direction: $vec, cos_outer: $real, cos_inner: $real, exponent: Option<$real>, l: $vec) -> $real {
            // A zero spot direction has no cone: the spot contributes nothing.
            if direction.dot(direction) == 0.0 {
                return 0.0;
            }
            let cos_angle = direction.dot(-l);
            match exponent {
                Some(e) => {
                    if cos_angle < cos_outer {
                        0.0
                    } else if e == 0.0 {
                        1.0
                    } else {
                        cos_pow(cos_angle.max(0.0), e)
                    }
                }
                None => {
                    let scale = 1.0 / (cos_inner - cos_outer).max(1e-3);
                    let a = ((cos_angle - cos_outer) * scale).clamp(0.0, 1.0);
                    a * a
                }
            }
        }

        pub fn specular_base(model: SpecularModel, n: $vec, l: $vec, view: $vec) -> $real {
            match model {
                SpecularModel::Phong => view.dot(2.0 * l.dot(n) * n - l),
                SpecularModel::BlinnPhong => {
                    let h = l + view;
                    let hh = h.dot(h);
                    if hh < 1e-12 {
                        0.0
                    } else {
                        n.dot(h / hh.sqrt())
                    }
                }
            }
        }

        /// One light's contribution at `p` with unit normal `n` and unit view vector `view` (towards the eye).
        pub fn light_contribution(light: &Light, m: &Material, model: SpecularModel, p: $vec, n: $vec, view: $vec) -> $vec {
            let (l, att) = match light.kind {
                Kind::Directional => (-light.direction, 1.0),
                Kind::Point | Kind::Spot { .. } => {
                    let to_light = light.position - p;
                    let d = to_light.length();
                    if d == 0.0 {
                        return $vec::ZERO;
                    }
                    let l = to_light / d;
                    let mut att = distance_attenuation(&light.attenuation, d);
                    if let Kind::Spot { cos_outer, cos_inner, exponent } = light.kind {
                        att *= spot_attenuation(light.direction, cos_outer, cos_inner, exponent, l);
                    }
                    (l, att)
                }
            };
            let n_dot_l = n.dot(l);
            if n_dot_l <= 0.0 || att <= 0.0 {
                return $vec::ZERO;
            }
            let mut bracket = m.kd * n_dot_l;
            let base = specular_base(model, n, l, view);
            if n_dot_l > SPECULAR_HORIZON && base > 0.0 && m.ks.max_element() > 0.0 {
                bracket += m.ks * cos_pow(base, m.shininess);
            }
            let c = att * light.intensity * bracket;
            // A contribution that is NaN in any channel is dropped.
            if (c.x + c.y + c.z).is_nan() {
                $vec::ZERO
            } else {
                c
            }
        }

        /// The whole equation at one point: emission, ambient and every light. `n == 0` means no usable normal
        /// (ambient only), as on the GPU. `p` and `eye` share the lights' origin.
        pub fn shade(lights: &[Light], m: &Material, ambient: $vec, model: SpecularModel, p: $vec, n: $vec, eye: $vec) -> $vec {
            let a = m.ka * ambient;
            // A NaN emission or ambient term is 0; the sum is sanitised as every shader's colour write is.
            let finite_or_zero = |c: $vec| if (c.x + c.y + c.z).is_nan() { $vec::ZERO } else { c };
            let mut color = finite_or_zero(m.ke) + finite_or_zero(a);
            let to_eye = eye - p;
            let dist = to_eye.length();
            if n == $vec::ZERO || dist == 0.0 {
                return sanitize(color);
            }
            let view = to_eye / dist;
            for light in lights {
                color += light_contribution(light, m, model, p, n, view);
            }
            sanitize(color)
        }
    };
}

/// The reference precision: every accuracy claim is measured against this.
pub mod f64 {
    lighting_equation!(f64, DVec3);
}

/// The CPU baseline of the benchmarks (same equation, the GPU's precision).
pub mod f32 {
    lighting_equation!(f32, Vec3);
}

// Wrappers over the f64 reference that take the scene's own types, converting on every call: for
// tests and single evaluations, not for loops over pixels (convert once with f64::Light instead).
use crate::options::SpecularModel;
use crate::scene::{Light, Material, SpotFalloff};
use glam::DVec3;

pub use self::f64::specular_base;

pub fn spot_attenuation(direction: DVec3, inner: f64, outer: f64, falloff: SpotFalloff, l: DVec3) -> f64 {
    let exponent = match falloff {
        SpotFalloff::Smooth => None,
        SpotFalloff::Exponent(e) => Some(e),
    };
    self::f64::spot_attenuation(direction, outer.cos(), inner.cos(), exponent, l)
}

pub fn light_contribution(light: &Light, m: &Material, model: SpecularModel, p: DVec3, n: DVec3, v: DVec3) -> DVec3 {
    self::f64::light_contribution(&self::f64::Light::camera_relative(light, DVec3::ZERO), &m.into(), model, p, n, v)
}

#[cfg(test)]
mod tests {
    use super::f64::{shade, Material};
    use crate::options::SpecularModel;
    use glam::DVec3;

    #[test]
    fn emission_is_a_constant_term_and_a_nan_emission_is_dropped() {
        let m =
            Material { ke: DVec3::new(0.5, 0.25, 0.0), ka: DVec3::splat(0.5), kd: DVec3::ONE, ks: DVec3::ZERO, shininess: 1.0 };
        let ambient = DVec3::new(0.2, 0.2, 0.2);
        // No lights, and no normal: emission plus ambient.
        let c = shade(&[], &m, ambient, SpecularModel::BlinnPhong, DVec3::ZERO, DVec3::ZERO, DVec3::Z);
        assert_eq!(c, DVec3::new(0.6, 0.35, 0.1));
        let nan = Material { ke: DVec3::new(f64::NAN, 0.0, 0.0), ..m };
        let c = shade(&[], &nan, ambient, SpecularModel::BlinnPhong, DVec3::ZERO, DVec3::Z, DVec3::Z);
        assert_eq!(c, DVec3::splat(0.1), "a NaN ke leaves ambient alone");
    }
}
