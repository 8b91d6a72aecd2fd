//! What a caller changes about a loaded scene without editing its file: where the lights come from
//! (the scene's, a default rig fixed to the camera, both or none), lights added by description, the
//! ambient and background terms, the camera, and the exposure of the written image.
//!
//! The command line's flags and a batch job's fields both end up in one [`SceneOverrides`] (it
//! deserialises from JSON with the flags' names: `{"lights": "default", "ambient": [0.1, 0.1, 0.1],
//! "exposure": 1.0, "light": ["directional,dir=0,-1,0"], "camera-eye": [0, 1, 5]}`), and
//! [`SceneOverrides::apply`] is the one place that turns a loaded scene and its view into what is
//! rendered. Exposure is not applied here: it scales the image where it is written
//! ([`crate::output::WriteOptions::exposure`]), the same for every format. The rules, with examples,
//! are in docs/lighting-options.md.

use super::validate::in_range;
use super::{Attenuation, Camera, Light, LightKind, Projection, Scene, SpotFalloff};
use crate::camera::{camera_to_world, View};
use crate::error::{Error, Result};
use crate::options::Named;
use glam::{DMat3, DVec3};

/// Where the rendered lights come from. Without a choice ([`SceneOverrides::lights`] `None`) the
/// scene's lights are used, or the default rig when the scene (with the added lights) has none.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum LightSource {
    /// The scene's lights only, even when there are none.
    Scene,
    /// The default rig only: the scene's lights are dropped.
    Default,
    /// The scene's lights and the default rig.
    Both,
    /// No lights: only the ambient term (and lights added with `--light`).
    None,
}

impl Named for LightSource {
    const ALL: &'static [Self] = &[LightSource::Scene, LightSource::Default, LightSource::Both, LightSource::None];
    fn name(self) -> &'static str {
        match self {
            LightSource::Scene => "scene",
            LightSource::Default => "default",
            LightSource::Both => "both",
            LightSource::None => "none",
        }
    }
    fn help(self) -> &'static str {
        match self {
            LightSource::Scene => "the scene's lights only, even when it has none",
            LightSource::Default => {
                "the default rig (key and fill fixed to the camera, small ambient) instead of the scene's lights"
            }
            LightSource::Both => "the scene's lights and the default rig",
            LightSource::None => "no lights: ambient only (and any --light)",
        }
    }
}

/// The default rig's key light: travelling from above, left and behind the camera (camera space,
/// −Z is the view direction), grey intensity [`KEY_INTENSITY`].
pub const KEY_DIRECTION: [f64; 3] = [0.5, -0.6, -0.6];
pub const KEY_INTENSITY: f64 = 0.8;
/// The fill light: from the right, a little below the key, weaker, so the key's shadow side is not
/// black.
pub const FILL_DIRECTION: [f64; 3] = [-0.6, -0.1, -0.5];
pub const FILL_INTENSITY: f64 = 0.3;
/// The ambient intensity the rig adds to the scene's (grey).
pub const RIG_AMBIENT: f64 = 0.05;

/// The default rig for a camera: two directional lights fixed to it (so every view of a light-less
/// scene is lit from the viewer's side), named "default key" and "default fill".
pub fn default_rig(camera_to_world: &glam::DMat4) -> [Light; 2] {
    let rotation = DMat3::from_mat4(*camera_to_world);
    let light = |name: &str, direction: [f64; 3], intensity: f64| Light {
        name: Some(name.into()),
        kind: LightKind::Directional,
        position: DVec3::ZERO,
        direction: (rotation * DVec3::from(direction)).normalize(),
        intensity: DVec3::splat(intensity),
        attenuation: Attenuation::Khr { range: None },
    };
    [light("default key", KEY_DIRECTION, KEY_INTENSITY), light("default fill", FILL_DIRECTION, FILL_INTENSITY)]
}

/// A light described in one string, `KIND,KEY=VALUE,...` (world space; angles in degrees):
/// `directional,dir=0,-1,-1,intensity=3,color=1,1,1`, `point,pos=0,2,0,intensity=10,range=8`,
/// `spot,pos=0,3,0,dir=0,-1,0,inner=15,outer=30`. Vector values are the numbers after the key up to
/// the next `KEY=`. `dir` is the direction the light travels; `intensity` defaults to 1, `color` to
/// 1,1,1, `range` to none (KHR's 1/d²), `inner` to 0 and `outer` to 45.
#[derive(Clone, Debug, PartialEq, serde::Deserialize)]
#[serde(try_from = "String")]
pub struct LightSpec {
    /// The light, in world space.
    pub light: Light,
}

/// The keys each kind of light takes.
const DIRECTIONAL_KEYS: &[&str] = &["dir", "intensity", "color"];
const POINT_KEYS: &[&str] = &["pos", "intensity", "color", "range"];
const SPOT_KEYS: &[&str] = &["pos", "dir", "intensity", "color", "range", "inner", "outer"];

impl std::str::FromStr for LightSpec {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        let mut parts = s.split(',');
        let kind = parts.next().unwrap_or_default().trim();
        let keys = match kind {
            "directional" => DIRECTIONAL_KEYS,
            "point" => POINT_KEYS,
            "spot" => SPOT_KEYS,
            other => return Err(format!("unknown light kind '{other}' (expected directional, point or spot)")),
        };
        // (key, its value text) in order; a part without '=' continues the previous key's value.
        let mut fields: Vec<(&str, String)> = Vec::new();
        for part in parts {
            let part = part.trim();
            match part.split_once('=') {
                Some((key, value)) => {
                    let key = key.trim();
                    if !keys.contains(&key) {
                        return Err(format!("a {kind} light takes no '{key}' (its keys: {})", keys.join(", ")));
                    }
                    if fields.iter().any(|(k, _)| *k == key) {
                        return Err(format!("'{key}' is given twice"));
                    }
                    fields.push((key, value.trim().to_string()));
                }
                None => match fields.last_mut() {
                    Some((_, value)) => {
                        value.push(',');
                        value.push_str(part);
                    }
                    None => return Err(format!("'{part}' is not KEY=VALUE (a {kind} light takes {})", keys.join(", "))),
                },
            }
        }
        let get = |key: &str| fields.iter().find(|(k, _)| *k == key).map(|(_, v)| v.as_str());
        let scalar = |key: &str, default: f64| -> Result<f64, String> {
            match get(key) {
                None => Ok(default),
                Some(v) => v
                    .parse::<f64>()
                    .ok()
                    .filter(|x| x.is_finite())
                    .ok_or_else(|| format!("{key}={v}: expected one finite number")),
            }
        };
        let vector = |key: &str| get(key).map(|v| parse_vec3(v).map_err(|e| format!("{key}={v}: {e}"))).transpose();
        let required = |key: &str| vector(key)?.ok_or_else(|| format!("a {kind} light needs {key}=X,Y,Z"));

        let intensity = scalar("intensity", 1.0)?;
        if intensity < 0.0 {
            return Err(format!("intensity={}: must be >= 0", crate::error::number(intensity)));
        }
        let color = vector("color")?.unwrap_or(DVec3::ONE);
        if color.min_element() < 0.0 {
            return Err(format!("color={}: must be >= 0", get("color").unwrap_or_default()));
        }
        let intensity_rgb = color * intensity;
        if !intensity_rgb.as_vec3().is_finite() {
            return Err("color × intensity is beyond the f32 range".into());
        }
        let range = match get("range") {
            None => None,
            Some(v) => Some(
                v.parse::<f64>()
                    .ok()
                    .filter(|r| r.is_finite() && *r > 0.0)
                    .ok_or_else(|| format!("range={v}: expected a finite number > 0"))?,
            ),
        };
        let position = if kind == "directional" { DVec3::ZERO } else { required("pos")? };
        if !in_range(position) {
            return Err(format!("pos={}: beyond ±2^62", get("pos").unwrap_or_default()));
        }
        let direction = if kind == "point" {
            DVec3::NEG_Z
        } else {
            let d = required("dir")?;
            d.try_normalize().ok_or_else(|| format!("dir={}: must not be zero", get("dir").unwrap_or_default()))?
        };
        let light_kind = match kind {
            "directional" => LightKind::Directional,
            "point" => LightKind::Point,
            _ => {
                let (inner, outer) = (scalar("inner", 0.0)?, scalar("outer", 45.0)?);
                if !(0.0 <= inner && inner <= outer && outer <= 90.0) {
                    return Err(format!(
                        "inner={inner}, outer={outer}: the cone angles need 0 <= inner <= outer <= 90 (degrees)"
                    ));
                }
                LightKind::Spot { inner_cone: inner.to_radians(), outer_cone: outer.to_radians(), falloff: SpotFalloff::Smooth }
            }
        };
        Ok(LightSpec {
            light: Light {
                name: Some(format!("--light {}", s.trim())),
                kind: light_kind,
                position,
                direction,
                intensity: intensity_rgb,
                attenuation: Attenuation::Khr { range },
            },
        })
    }
}

impl TryFrom<String> for LightSpec {
    type Error = String;
    fn try_from(s: String) -> Result<Self, String> {
        s.parse().map_err(|e| format!("light '{s}': {e}"))
    }
}

/// Three finite numbers separated by commas ("0,-1,-1"), or one, repeated ("0.1" is 0.1,0.1,0.1 —
/// a grey colour; for positions and directions give all three).
pub fn parse_vec3(s: &str) -> Result<DVec3, String> {
    let numbers: Vec<&str> = s.split(',').map(str::trim).collect();
    let values = numbers
        .iter()
        .map(|n| n.parse::<f64>().ok().filter(|x| x.is_finite()).ok_or_else(|| format!("'{n}' is not a finite number")))
        .collect::<Result<Vec<f64>, String>>()?;
    match values[..] {
        [x, y, z] => Ok(DVec3::new(x, y, z)),
        _ => Err(format!("expected 3 numbers X,Y,Z, got {}", values.len())),
    }
}

/// A linear RGB colour: "R,G,B", or one number for a grey.
pub fn parse_rgb(s: &str) -> Result<DVec3, String> {
    let c = match s.trim().parse::<f64>() {
        Ok(grey) if !s.contains(',') => DVec3::splat(grey),
        _ => parse_vec3(s).map_err(|e| format!("{e} (or one number for a grey)"))?,
    };
    if !(c.as_vec3().is_finite() && c.min_element() >= 0.0) {
        return Err(format!("'{s}': each channel must be finite and >= 0"));
    }
    Ok(c)
}

/// `--look-at EYE:TARGET[:UP]`, each part X,Y,Z: the camera at EYE looking at TARGET.
#[derive(Clone, Copy, Debug, PartialEq, serde::Deserialize)]
#[serde(try_from = "String")]
pub struct LookAt {
    pub eye: [f64; 3],
    pub target: [f64; 3],
    pub up: Option<[f64; 3]>,
}

impl std::str::FromStr for LookAt {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let parts: Vec<&str> = s.split(':').collect();
        if !(2..=3).contains(&parts.len()) {
            return Err(format!("expected EYE:TARGET[:UP] (each X,Y,Z), got {} part(s)", parts.len()));
        }
        let names = ["EYE", "TARGET", "UP"];
        let v = |i: usize| parse_vec3(parts[i]).map(|v| v.to_array()).map_err(|e| format!("{} '{}': {e}", names[i], parts[i]));
        Ok(LookAt { eye: v(0)?, target: v(1)?, up: parts.get(2).map(|_| v(2)).transpose()? })
    }
}

impl TryFrom<String> for LookAt {
    type Error = String;
    fn try_from(s: String) -> Result<Self, String> {
        s.parse().map_err(|e| format!("look-at '{s}': {e}"))
    }
}

/// Changes to the camera a render starts from (the scene's chosen camera, or the framing camera).
/// Given an eye, the camera looks at `target` (default: the centre of the scene's bounds); given
/// only a target, it turns there from where it is; `up` defaults to +Y (glTF's up). `yfov` is in
/// degrees and makes the camera perspective. A moved camera's near plane is set from the scene's
/// bounds (half the distance to the nearest point of the box, at least 1/1000 of its radius); a
/// camera that only turns or zooms keeps its near and far planes.
#[derive(Clone, Debug, Default, PartialEq, serde::Deserialize)]
#[serde(default, rename_all = "kebab-case")]
pub struct CameraOverride {
    #[serde(rename = "camera-eye")]
    pub eye: Option<[f64; 3]>,
    #[serde(rename = "camera-target")]
    pub target: Option<[f64; 3]>,
    #[serde(rename = "camera-up")]
    pub up: Option<[f64; 3]>,
    /// Vertical field of view in degrees.
    pub yfov: Option<f64>,
    /// The same as `eye`, `target` and `up` in one value; not together with them.
    pub look_at: Option<LookAt>,
}

impl CameraOverride {
    pub fn is_empty(&self) -> bool {
        *self == CameraOverride::default()
    }

    /// `base` changed as this override says, for `scene` (its values checked by
    /// [`SceneOverrides::check`]).
    fn camera(&self, base: &Camera, scene: &Scene) -> Result<Camera> {
        let err = |m: String| Error::Options(m);
        let (eye, target, up) = match self.look_at {
            Some(l) => (Some(l.eye), Some(l.target), l.up),
            None => (self.eye, self.target, self.up),
        };
        let (eye, target, up) = (eye.map(DVec3::from), target.map(DVec3::from), up.map(DVec3::from));
        for (name, v) in [("eye", eye), ("target", target), ("up", up)] {
            if v.is_some_and(|v| !(v.is_finite() && in_range(v))) {
                return Err(err(format!("--camera-{name}: coordinates must be finite and within ±2^62")));
            }
        }
        let mut camera = base.clone();
        let (lo, hi) = scene.bounds().unwrap_or((DVec3::splat(-1.0), DVec3::splat(1.0)));
        if eye.is_some() || target.is_some() || up.is_some() {
            let base_eye = base.camera_to_world.w_axis.truncate();
            let base_forward = -base.camera_to_world.z_axis.truncate();
            let new_eye = eye.unwrap_or(base_eye);
            let new_target = match (target, eye) {
                (Some(t), _) => t,
                (None, Some(_)) => (lo + hi) / 2.0,
                (None, None) => base_eye + base_forward,
            };
            let up = up.unwrap_or(DVec3::Y);
            let forward = new_target - new_eye;
            if forward.length_squared() == 0.0 {
                return Err(err(format!(
                    "the camera's eye {} and target {} are the same point",
                    crate::error::numbers(&new_eye.to_array()),
                    crate::error::numbers(&new_target.to_array())
                )));
            }
            if up.try_normalize().is_none_or(|u| forward.normalize().cross(u).length() < 1e-9) {
                return Err(err(format!(
                    "--camera-up {} is zero or parallel to the view direction {}",
                    crate::error::numbers(&up.to_array()),
                    crate::error::numbers(&forward.normalize().to_array())
                )));
            }
            camera.camera_to_world = camera_to_world(new_eye, new_target, up);
            camera.name = Some("camera from the command line".into());
        }
        let moved = eye.is_some_and(|e| e != base.camera_to_world.w_axis.truncate());
        let new_eye = camera.camera_to_world.w_axis.truncate();
        // The nearest and farthest the scene's box can be from the eye.
        let nearest = (lo - new_eye).max(new_eye - hi).max(DVec3::ZERO).length();
        let farthest = (lo - new_eye).abs().max((hi - new_eye).abs()).length();
        let radius = ((hi - lo).length() / 2.0).max(1e-6);
        let near_from_bounds = (0.5 * nearest).max(1e-3 * radius);
        if let Some(degrees) = self.yfov {
            let (znear, zfar) = match base.projection {
                Projection::Perspective { znear, zfar, .. } if !moved => (znear, zfar),
                _ => (near_from_bounds, None),
            };
            camera.projection = Projection::Perspective { yfov: degrees.to_radians(), znear, zfar };
        } else if moved {
            camera.projection = match base.projection {
                Projection::Perspective { yfov, .. } => Projection::Perspective { yfov, znear: near_from_bounds, zfar: None },
                Projection::Orthographic { ymag, znear, zfar } => {
                    Projection::Orthographic { ymag, znear, zfar: zfar.max(znear + 1.01 * farthest) }
                }
            };
        }
        Ok(camera)
    }
}

/// Everything a render may change about a scene without editing it; `Default` changes nothing
/// except that a scene without lights gets the default rig.
#[derive(Clone, Debug, Default, PartialEq, serde::Deserialize)]
#[serde(default, rename_all = "kebab-case")]
pub struct SceneOverrides {
    /// Where the lights come from (None: the scene's, or the default rig when there are none).
    pub lights: Option<LightSource>,
    /// Lights added to whatever `lights` chose (`--light`, repeatable).
    #[serde(rename = "light")]
    pub extra_lights: Vec<LightSpec>,
    /// Replaces the ambient intensity I_a (after the rig's is added).
    pub ambient: Option<[f64; 3]>,
    /// Replaces the background colour.
    pub background: Option<[f64; 3]>,
    /// EV: the written image's linear values are multiplied by 2^exposure (0: unchanged).
    pub exposure: f64,
    #[serde(flatten)]
    pub camera: CameraOverride,
}

/// What [`SceneOverrides::apply`] gives: the scene and view to render, and what to tell the user
/// (one line each; the engine does not print, the command line does).
#[derive(Clone, Debug)]
pub struct Overridden {
    pub scene: Scene,
    pub view: View,
    pub notices: Vec<String>,
}

/// The largest |exposure| accepted: 2^±64 already takes any lit value out of f32's useful range.
pub const MAX_EXPOSURE: f64 = 64.0;

impl SceneOverrides {
    /// Checks the values no parser checked (a job file's numbers), with one-line errors.
    pub fn check(&self) -> Result<()> {
        let err = |m: String| Err(Error::Options(m));
        for (name, c) in [("ambient", self.ambient), ("background", self.background)] {
            if let Some(c) = c {
                let c = DVec3::from(c);
                if !(c.as_vec3().is_finite() && c.min_element() >= 0.0) {
                    return err(format!(
                        "--{name} {}: each channel must be finite and >= 0",
                        crate::error::numbers(&c.to_array())
                    ));
                }
            }
        }
        if let Some(degrees) = self.camera.yfov {
            if !(degrees > 0.0 && degrees < 180.0) {
                return err(format!("--yfov {}: must be between 0 and 180 degrees", crate::error::number(degrees)));
            }
        }
        if self.camera.look_at.is_some()
            && (self.camera.eye.is_some() || self.camera.target.is_some() || self.camera.up.is_some())
        {
            return err("--look-at and --camera-eye/--camera-target/--camera-up contradict each other".into());
        }
        if !(self.exposure.is_finite() && self.exposure.abs() <= MAX_EXPOSURE) {
            return err(format!(
                "--exposure {}: must be a finite number of stops within ±{MAX_EXPOSURE}",
                crate::error::number(self.exposure)
            ));
        }
        Ok(())
    }

    /// The scene and view to render: `view` (the camera chosen from the scene, for the image size)
    /// changed by the camera override, the lights chosen and added, ambient and background
    /// replaced. The result is checked as a loaded scene is (and the view's range).
    pub fn apply(&self, mut scene: Scene, view: View) -> Result<Overridden> {
        let (view, notices) = self.apply_in_place(&mut scene, view)?;
        Ok(Overridden { scene, view, notices })
    }

    /// As [`apply`](Self::apply), changing `scene` in place: only its lights, ambient and
    /// background, so a caller that renders many views of one scene (the batch runner) can put them
    /// back without copying the geometry. Returns the view and the notices.
    pub fn apply_in_place(&self, scene: &mut Scene, view: View) -> Result<(View, Vec<String>)> {
        self.check()?;
        let base = Camera { name: None, camera_to_world: view.camera_to_world, projection: view.projection };
        let camera = if self.camera.is_empty() { base } else { self.camera.camera(&base, scene)? };
        let view = View { camera_to_world: camera.camera_to_world, projection: camera.projection, ..view };
        let mut notices = Vec::new();
        let source = match self.lights {
            Some(source) => source,
            None if scene.lights.is_empty() && self.extra_lights.is_empty() => {
                notices.push(format!(
                    "the scene has no lights: using the default rig (a key and a fill light fixed to the camera, ambient {RIG_AMBIENT}); --lights scene renders it unlit"
                ));
                LightSource::Default
            }
            None => LightSource::Scene,
        };
        let rig = matches!(source, LightSource::Default | LightSource::Both);
        if matches!(source, LightSource::Default | LightSource::None) {
            scene.lights.clear();
        }
        if rig {
            scene.lights.extend(default_rig(&view.camera_to_world));
            scene.ambient += DVec3::splat(RIG_AMBIENT);
        }
        scene.lights.extend(self.extra_lights.iter().map(|l| l.light.clone()));
        if let Some(a) = self.ambient {
            scene.ambient = DVec3::from(a);
        }
        if let Some(b) = self.background {
            scene.background = DVec3::from(b);
        }
        // The geometry is as loaded (and validated then); what changed is checked.
        super::validate::lighting(scene).map_err(Error::InvalidScene)?;
        if !self.camera.is_empty() {
            super::validate::camera(&camera).map_err(|e| Error::Options(format!("the camera from the overrides: {e}")))?;
            view.check_range(scene)?;
        }
        Ok((view, notices))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec(s: &str) -> Result<Light, String> {
        s.parse::<LightSpec>().map(|l| l.light)
    }

    #[test]
    fn light_specs_parse_with_defaults() {
        let d = spec("directional,dir=0,-1,-1,intensity=3,color=1,0.5,0").unwrap();
        assert_eq!(d.kind, LightKind::Directional);
        assert!((d.direction - DVec3::new(0.0, -1.0, -1.0).normalize()).length() < 1e-15);
        assert_eq!(d.intensity, DVec3::new(3.0, 1.5, 0.0));
        let p = spec("point,pos=1,2,3,range=8").unwrap();
        assert_eq!((p.kind, p.position, p.intensity), (LightKind::Point, DVec3::new(1.0, 2.0, 3.0), DVec3::ONE));
        assert_eq!(p.attenuation, Attenuation::Khr { range: Some(8.0) });
        let s = spec("spot, pos=0,3,0, dir=0,-1,0, inner=15, outer=30").unwrap();
        let LightKind::Spot { inner_cone, outer_cone, falloff } = s.kind else { panic!("{s:?}") };
        assert!((inner_cone - 15f64.to_radians()).abs() < 1e-15 && (outer_cone - 30f64.to_radians()).abs() < 1e-15);
        assert_eq!(falloff, SpotFalloff::Smooth);
        let s = spec("spot,pos=0,3,0,dir=0,-1,0").unwrap();
        assert!(matches!(s.kind, LightKind::Spot { inner_cone: 0.0, outer_cone, .. } if outer_cone == 45f64.to_radians()));
    }

    #[test]
    fn bad_light_specs_name_the_bad_part() {
        for (s, expected) in [
            ("area,pos=0,0,0", "unknown light kind 'area'"),
            ("", "unknown light kind ''"),
            ("directional", "needs dir=X,Y,Z"),
            ("point,intensity=2", "needs pos=X,Y,Z"),
            ("spot,pos=0,1,0", "needs dir=X,Y,Z"),
            ("directional,dir=0,-1", "dir=0,-1: expected 3 numbers X,Y,Z, got 2"),
            ("directional,dir=0,-1,0,1", "dir=0,-1,0,1: expected 3 numbers X,Y,Z, got 4"),
            ("directional,dir=0,0,0", "dir=0,0,0: must not be zero"),
            ("directional,dir=0,x,0", "'x' is not a finite number"),
            ("directional,dir=0,-1,0,intensity=-1", "intensity=-1: must be >= 0"),
            ("directional,dir=0,-1,0,intensity=nan", "intensity=nan: expected one finite number"),
            ("directional,dir=0,-1,0,intensity=inf", "intensity=inf: expected one finite number"),
            ("directional,dir=0,-1,0,color=1,-1,1", "color=1,-1,1: must be >= 0"),
            ("directional,pos=0,1,0,dir=0,-1,0", "a directional light takes no 'pos'"),
            ("point,pos=0,1,0,dir=0,-1,0", "a point light takes no 'dir'"),
            ("point,pos=0,1,0,range=0", "range=0: expected a finite number > 0"),
            ("point,pos=0,1,0,pos=1,1,1", "'pos' is given twice"),
            ("point,0,1,0", "'0' is not KEY=VALUE"),
            ("spot,pos=0,1,0,dir=0,-1,0,inner=40,outer=30", "need 0 <= inner <= outer <= 90"),
            ("spot,pos=0,1,0,dir=0,-1,0,outer=91", "need 0 <= inner <= outer <= 90"),
            ("point,pos=1e300,0,0", "beyond ±2^62"),
            ("point,pos=0,1,0,intensity=1e300,color=1e300,1,1", "beyond the f32 range"),
        ] {
            let e = spec(s).expect_err(s);
            assert!(e.contains(expected), "'{s}': '{e}' does not contain '{expected}'");
            assert!(!e.contains('\n'), "'{s}': {e}");
        }
    }

    #[test]
    fn vectors_colours_and_look_at_parse() {
        assert_eq!(parse_vec3(" 1, -2.5 ,3e1").unwrap(), DVec3::new(1.0, -2.5, 30.0));
        assert!(parse_vec3("1,2").unwrap_err().contains("got 2"));
        assert_eq!(parse_rgb("0.25").unwrap(), DVec3::splat(0.25));
        assert_eq!(parse_rgb("0,0.5,1").unwrap(), DVec3::new(0.0, 0.5, 1.0));
        assert!(parse_rgb("-0.1").unwrap_err().contains(">= 0"));
        assert!(parse_rgb("1,1").unwrap_err().contains("got 2"));
        let l: LookAt = "0,1,5:0,0,0:0,1,0".parse().unwrap();
        assert_eq!(l, LookAt { eye: [0.0, 1.0, 5.0], target: [0.0; 3], up: Some([0.0, 1.0, 0.0]) });
        assert_eq!("0,1,5:0,0,0".parse::<LookAt>().unwrap().up, None);
        assert!("0,1,5".parse::<LookAt>().unwrap_err().contains("EYE:TARGET"));
        assert!("0,1,5:0,0".parse::<LookAt>().unwrap_err().contains("TARGET '0,0'"));
    }

    #[test]
    fn a_job_deserialises_with_the_flags_names() {
        let o: SceneOverrides = serde_json::from_str(
            r#"{"lights": "default", "ambient": [0.1, 0.1, 0.1], "exposure": 1.0, "light": ["directional,dir=0,-1,0"],
                "camera-eye": [0, 1, 5], "yfov": 40}"#,
        )
        .unwrap();
        assert_eq!(o.lights, Some(LightSource::Default));
        assert_eq!(o.ambient, Some([0.1; 3]));
        assert_eq!(o.exposure, 1.0);
        assert_eq!(o.extra_lights[0].light.kind, LightKind::Directional);
        assert_eq!((o.camera.eye, o.camera.yfov), (Some([0.0, 1.0, 5.0]), Some(40.0)));
        let look: SceneOverrides = serde_json::from_str(r#"{"look-at": "0,1,5:0,0,0", "lights": "none"}"#).unwrap();
        assert_eq!(look.camera.look_at.map(|l| l.eye), Some([0.0, 1.0, 5.0]));
        assert_eq!(serde_json::from_str::<SceneOverrides>("{}").unwrap(), SceneOverrides::default());
        let e = serde_json::from_str::<SceneOverrides>(r#"{"light": ["point"]}"#).unwrap_err().to_string();
        assert!(e.contains("light 'point': a point light needs pos=X,Y,Z"), "{e}");
        let e = serde_json::from_str::<SceneOverrides>(r#"{"lights": "all"}"#).unwrap_err().to_string();
        assert!(e.contains("all"), "{e}");
    }
}
