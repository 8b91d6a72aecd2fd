//! What the scene's lights use, as specialisation constants: code for features a scene lacks is
//! removed when the pipeline is compiled (lighting.glsl, "model no more than a scene needs").

use super::interface;
use super::reflection::{spec, SpecId};
use crate::options::SpecularModel;
use crate::scene::{Attenuation, LightKind, Scene, SpotFalloff};

/// Which features the scene's lights use: the specialisation constants SCENE_HAS_* of lighting.glsl.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default, serde::Serialize)]
pub struct SceneFeatures {
    pub directional: bool,
    pub point: bool,
    pub smooth_spot: bool,
    pub exponent_spot: bool,
    pub polynomial: bool,
    pub khr: bool,
    /// Any KHR light with a range (its window (1 − (d/range)⁴)).
    pub range: bool,
    /// Any material that emits (ke ≠ 0, or an emissive texture).
    pub emissive: bool,
}

impl SceneFeatures {
    pub fn of(scene: &Scene) -> Self {
        let mut f = SceneFeatures {
            emissive: scene.materials.iter().any(|m| m.emissive != glam::DVec3::ZERO || m.inputs.emissive.is_some()),
            ..SceneFeatures::default()
        };
        for l in &scene.lights {
            match l.kind {
                LightKind::Directional => f.directional = true,
                LightKind::Point => f.point = true,
                LightKind::Spot { falloff: SpotFalloff::Smooth, .. } => f.smooth_spot = true,
                LightKind::Spot { falloff: SpotFalloff::Exponent(_), .. } => f.exponent_spot = true,
            }
            if !matches!(l.kind, LightKind::Directional) {
                match l.attenuation {
                    Attenuation::Khr { range } => {
                        f.khr = true;
                        f.range |= range.is_some();
                    }
                    Attenuation::Polynomial { .. } => f.polynomial = true,
                }
            }
        }
        f
    }

    /// Every feature on: one pipeline that handles any scene.
    pub fn all() -> Self {
        SceneFeatures {
            directional: true,
            point: true,
            smooth_spot: true,
            exponent_spot: true,
            polynomial: true,
            khr: true,
            range: true,
            emissive: true,
        }
    }

    pub fn spot(&self) -> bool {
        self.smooth_spot || self.exponent_spot
    }

    /// The SCENE_HAS_* specialisation constants: (constant_id, value) pairs for constant_ids 1–3,
    /// 11–14, 17 and 18.
    pub fn spec_constants(&self) -> [(SpecId, u32); 9] {
        let b = |on: bool| on as u32;
        [
            (spec::SCENE_HAS_SPOT, b(self.spot())),
            (spec::SCENE_HAS_POLYNOMIAL, b(self.polynomial)),
            (spec::SCENE_HAS_KHR, b(self.khr)),
            (spec::SCENE_HAS_DIRECTIONAL, b(self.directional)),
            (spec::SCENE_HAS_POINT, b(self.point)),
            (spec::SCENE_HAS_SMOOTH_SPOT, b(self.smooth_spot)),
            (spec::SCENE_HAS_EXPONENT_SPOT, b(self.exponent_spot)),
            (spec::SCENE_HAS_RANGE, b(self.range)),
            (spec::SCENE_HAS_EMISSIVE, b(self.emissive)),
        ]
    }
}

/// The specialisation constants of lighting.glsl, which every lighting shader includes: the
/// specular model and the scene's features.
pub fn lighting_constants(specular: SpecularModel, features: SceneFeatures) -> Vec<(SpecId, u32)> {
    let model = match specular {
        SpecularModel::BlinnPhong => interface::specular::BLINN_PHONG,
        SpecularModel::Phong => interface::specular::PHONG,
    };
    std::iter::once((spec::SPECULAR_MODEL, model)).chain(features.spec_constants()).collect()
}
