//! The job manifest: JSON Lines, one job object per line, every key optional except where a job
//! needs it (`scene`, `output`). The command line's flags are the defaults of every job; a job's
//! keys override them. Keys are the `illume render` flags' names (`gbuffer-position`, or with
//! underscores), with the same values and defaults.
//!
//! Every line is parsed and checked before anything renders: a malformed line is an error that
//! names its line and key.

use crate::aov::Aov;
use crate::error::{Error, Result};
use crate::gbuffer_layout::{GBufferLayout, NormalEncoding, PositionEncoding};
use crate::options::{Culling, Named, RenderOptions, Shading, ShadingMethod, Specialization, SpecularModel};
use crate::output::{ExrCompression, Transfer};
use crate::scene::overrides::{LightSource, LightSpec, SceneOverrides};
use crate::scene::AnimationSelection;
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// One job as written: every field optional, so that a line and the command line's defaults can be
/// merged key by key.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields, rename_all = "kebab-case")]
pub struct JobSpec {
    pub scene: Option<PathBuf>,
    /// An output path, or a template with `{scene}`, `{camera}`, `{frame}`, `{index}`.
    pub output: Option<String>,
    pub camera: Option<CameraSpec>,
    pub orbit: Option<Orbit>,
    pub width: Option<u32>,
    pub height: Option<u32>,
    pub shading: Option<String>,
    pub tolerance: Option<f64>,
    pub specular: Option<String>,
    #[serde(alias = "gbuffer_position")]
    pub gbuffer_position: Option<String>,
    #[serde(alias = "gbuffer_normal")]
    pub gbuffer_normal: Option<String>,
    pub culling: Option<String>,
    pub specialize: Option<bool>,
    pub transfer: Option<String>,
    /// Seconds on the animations' clock (the rest pose without it).
    pub time: Option<f64>,
    /// Frames at `fps` from `start` to `end` seconds (both included where they fall on a frame).
    pub frames: Option<FrameRange>,
    /// The animation `time` or `frames` sample, by index or name (default: all together).
    pub animation: Option<String>,
    /// Where the lights come from: `scene`, `default` (the rig), `both`, `none`.
    pub lights: Option<String>,
    /// Lights added, each as `--light` takes it (`directional,dir=0,-1,-1,intensity=3`).
    pub light: Option<Vec<String>>,
    pub ambient: Option<[f64; 3]>,
    pub background: Option<[f64; 3]>,
    /// EV: the image's linear values times 2^exposure before encoding.
    pub exposure: Option<f64>,
    /// AOV names (`depth`, `normal`, ...): written as EXR layers.
    pub aov: Option<Vec<String>>,
    /// Where the AOVs go: an `.exr` path or template (with `{aov}`: one file per AOV). Default: the
    /// layers of the output itself when it is an EXR, else the output's path with `.aov.exr`.
    #[serde(alias = "aov_output")]
    pub aov_output: Option<String>,
    /// How EXR files (the image and its AOVs) are compressed: `none`, `rle`, `zips`, `zip`, `piz`.
    #[serde(alias = "exr_compression")]
    pub exr_compression: Option<String>,
    /// The depth AOV also as a 16-bit PNG beside the output (`NAME.depth.png`): each pixel
    /// round(depth × this scale), PNG units per scene unit (1000: millimetres of a scene in metres).
    #[serde(alias = "depth_png16")]
    pub depth_png16: Option<f64>,
    /// The depth AOV also as a float32 NumPy `.npy` beside the output (`NAME.depth.npy`).
    #[serde(alias = "depth_npy")]
    pub depth_npy: Option<bool>,
    /// The camera each image was rendered through ([`crate::camera::ViewMetadata`]) as JSON beside
    /// the output (`NAME.json`).
    #[serde(alias = "camera_json")]
    pub camera_json: Option<bool>,
}

/// `random`'s values checked: a count, one radius range, ranges low ≤ high and finite, angles in range.
fn check_random(r: crate::camera::RandomPoses) -> std::result::Result<crate::camera::RandomPoses, String> {
    use crate::error::number;
    if r.count == 0 {
        return Err("random: count must be at least 1".into());
    }
    let radius = match (r.radius, r.radius_abs) {
        (Some(radius), None) => ("radius", radius),
        (None, Some(radius)) => ("radius_abs", radius),
        _ => return Err("random: give one of radius (bounding-sphere radii) and radius_abs (scene units)".into()),
    };
    let ranges = [radius, ("elevation", r.elevation), ("azimuth", r.azimuth), ("yfov", r.yfov)];
    for (name, [lo, hi]) in ranges {
        if !(lo.is_finite() && hi.is_finite() && lo <= hi) {
            return Err(format!("random: {name} [{}, {}] must be finite with low ≤ high", number(lo), number(hi)));
        }
    }
    let within = |name: &str, [lo, hi]: [f64; 2], min: f64, max: f64, open: bool| {
        let bad = if open { lo <= min || hi >= max } else { lo < min || hi > max };
        bad.then(|| format!("random: {name} [{}, {}] must lie within {min} to {max}", number(lo), number(hi)))
    };
    let checks = [
        within(radius.0, radius.1, 0.0, f64::INFINITY, true),
        within("elevation", r.elevation, -90.0, 90.0, false),
        within("yfov", r.yfov, 0.0, 180.0, true),
    ];
    if let Some(message) = checks.into_iter().flatten().next() {
        return Err(message);
    }
    if !(r.target_jitter.is_finite() && r.target_jitter >= 0.0) {
        return Err(format!("random: target_jitter {} must be finite and ≥ 0", number(r.target_jitter)));
    }
    Ok(r)
}

/// `frames`: seconds `start` to `end` at `fps` frames per second.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FrameRange {
    pub start: f64,
    pub end: f64,
    pub fps: f64,
}

impl FrameRange {
    /// The most frames one job may expand into.
    pub const MAX_FRAMES: usize = 1_000_000;

    /// Frame k's time: start + k / fps, for every k with that time ≤ end (within a millionth of a
    /// frame, so that 0 to 1 s at 24 fps is 25 frames, not 24 from rounding).
    pub fn times(&self) -> Vec<f64> {
        (0..self.count()).map(|k| self.time(k)).collect()
    }

    /// How many frames [`FrameRange::times`] has, without making them.
    pub fn count(&self) -> usize {
        ((self.end - self.start) * self.fps + 1e-6).floor() as usize + 1
    }

    /// Frame `k`'s time.
    pub fn time(&self, k: usize) -> f64 {
        self.start + k as f64 / self.fps
    }
}

/// When a job's images are drawn.
#[derive(Clone, Debug, PartialEq)]
pub enum Times {
    /// The rest pose.
    Rest,
    At(f64),
    Frames(FrameRange),
}

impl Times {
    /// How many images each camera of a job with these times gives.
    pub fn count(&self) -> usize {
        match self {
            Times::Rest | Times::At(_) => 1,
            Times::Frames(f) => f.count(),
        }
    }

    /// The time of image `k` (< [`Times::count`]), and its frame number for `frames`.
    pub fn at(&self, k: usize) -> (Option<f64>, Option<usize>) {
        match self {
            Times::Rest => (None, None),
            Times::At(t) => (Some(*t), None),
            Times::Frames(f) => (Some(f.time(k)), Some(k)),
        }
    }
}

/// `camera`: an index, a name, `"all"`, a camera given by its pose, or seeded random poses.
#[derive(Clone, Debug, PartialEq)]
pub enum CameraSpec {
    Index(usize),
    /// A camera's name, or `"all"`: every camera of the scene.
    Name(String),
    Pose {
        eye: [f64; 3],
        target: [f64; 3],
        up: [f64; 3],
        /// Vertical field of view in radians.
        yfov: f64,
    },
    /// `{"random": {...}}`: seeded random poses around the scene's bounds.
    Random {
        random: crate::camera::RandomPoses,
    },
}

/// Told apart by the value's shape, so that a bad value's error says what is wrong with it (an
/// untagged enum's says only that nothing matched).
impl<'de> Deserialize<'de> for CameraSpec {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        use serde::de::Error as _;
        use serde_json::Value;
        #[derive(Deserialize)]
        struct Pose {
            eye: [f64; 3],
            target: [f64; 3],
            #[serde(default = "default_up")]
            up: [f64; 3],
            #[serde(default = "default_yfov")]
            yfov: f64,
        }
        #[derive(Deserialize)]
        #[serde(deny_unknown_fields)]
        struct Random {
            random: crate::camera::RandomPoses,
        }
        let value = Value::deserialize(d)?;
        match value {
            Value::Number(n) => match n.as_u64().and_then(|i| usize::try_from(i).ok()) {
                Some(i) => Ok(CameraSpec::Index(i)),
                None => Err(D::Error::custom(format!("{n} is not a camera index"))),
            },
            Value::String(s) => Ok(CameraSpec::Name(s)),
            Value::Object(ref m) if m.contains_key("random") => serde_json::from_value::<Random>(value)
                .map(|r| CameraSpec::Random { random: r.random })
                .map_err(|e| D::Error::custom(format!("random: {e}"))),
            Value::Object(_) => serde_json::from_value::<Pose>(value)
                .map(|p| CameraSpec::Pose { eye: p.eye, target: p.target, up: p.up, yfov: p.yfov })
                .map_err(|e| D::Error::custom(format!("pose: {e}"))),
            _ => Err(D::Error::custom("must be an index, a name, \"all\", {\"eye\", \"target\", ...} or {\"random\": {...}}")),
        }
    }
}

fn default_up() -> [f64; 3] {
    [0.0, 1.0, 0.0]
}

fn default_yfov() -> f64 {
    crate::camera::FRAMING_YFOV
}

/// `orbit`: `count` cameras on a circle around the scene's bounds, `elevation` radians above the
/// horizontal plane through their centre.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Orbit {
    pub count: u32,
    #[serde(default)]
    pub elevation: f64,
}

/// Which cameras a job renders through.
#[derive(Clone, Debug, PartialEq)]
pub enum Cameras {
    /// The scene's first camera, else one framing the scene.
    Default,
    Index(usize),
    Name(String),
    /// Every camera of the scene.
    All,
    Pose {
        eye: [f64; 3],
        target: [f64; 3],
        up: [f64; 3],
        yfov: f64,
    },
    Orbit(Orbit),
    /// Seeded random poses, one image each.
    Random(crate::camera::RandomPoses),
}

/// A job with its keys checked and its paths resolved.
#[derive(Clone, Debug)]
pub struct Job {
    /// The manifest line it came from (1-based); `{index}` in output templates.
    pub line: usize,
    pub scene: PathBuf,
    /// The output template, resolved against the manifest's folder.
    pub output: PathBuf,
    pub cameras: Cameras,
    pub width: u32,
    pub height: u32,
    pub options: RenderOptions,
    pub transfer: Transfer,
    pub times: Times,
    pub animation: AnimationSelection,
    /// Lights, ambient, background and exposure (its camera part unused: `cameras` places the view).
    pub overrides: SceneOverrides,
    /// AOVs to write, each once, in the order asked.
    pub aovs: Vec<Aov>,
    /// The AOV output template, resolved (None: the default place, see [`JobSpec::aov_output`]).
    pub aov_output: Option<PathBuf>,
    /// How its EXR files are compressed.
    pub exr_compression: ExrCompression,
    /// The scale of its 16-bit depth PNG, when it writes one ([`JobSpec::depth_png16`]).
    pub depth_png16: Option<f64>,
    /// Whether it writes depth as `.npy` too.
    pub depth_npy: bool,
    /// Whether it writes its camera as `NAME.json` beside the output.
    pub camera_json: bool,
}

impl JobSpec {
    /// `self`'s keys, and `defaults`' where `self` has none.
    pub fn or(self, defaults: &JobSpec) -> JobSpec {
        let d = defaults.clone();
        JobSpec {
            scene: self.scene.or(d.scene),
            output: self.output.or(d.output),
            camera: self.camera.or(d.camera),
            orbit: self.orbit.or(d.orbit),
            width: self.width.or(d.width),
            height: self.height.or(d.height),
            shading: self.shading.or(d.shading),
            tolerance: self.tolerance.or(d.tolerance),
            specular: self.specular.or(d.specular),
            gbuffer_position: self.gbuffer_position.or(d.gbuffer_position),
            gbuffer_normal: self.gbuffer_normal.or(d.gbuffer_normal),
            culling: self.culling.or(d.culling),
            specialize: self.specialize.or(d.specialize),
            transfer: self.transfer.or(d.transfer),
            time: self.time.or(d.time),
            frames: self.frames.or(d.frames),
            animation: self.animation.or(d.animation),
            lights: self.lights.or(d.lights),
            light: self.light.or(d.light),
            ambient: self.ambient.or(d.ambient),
            background: self.background.or(d.background),
            exposure: self.exposure.or(d.exposure),
            aov: self.aov.or(d.aov),
            aov_output: self.aov_output.or(d.aov_output),
            exr_compression: self.exr_compression.or(d.exr_compression),
            depth_png16: self.depth_png16.or(d.depth_png16),
            depth_npy: self.depth_npy.or(d.depth_npy),
            camera_json: self.camera_json.or(d.camera_json),
        }
    }

    /// Checks every key and resolves relative paths against `base` (the manifest's folder).
    pub fn resolve(self, line: usize, base: &Path) -> std::result::Result<Job, KeyError> {
        let err = |key: &str, message: String| KeyError { key: key.to_string(), message };
        /// The value named `name` (of the key `key`), or a KeyError listing the possible names.
        fn parse<T: Named>(key: &str, name: &str) -> std::result::Result<T, KeyError> {
            T::from_name(name).ok_or_else(|| KeyError {
                key: key.to_string(),
                message: format!("'{name}' is not one of {}", T::ALL.iter().map(|v| v.name()).collect::<Vec<_>>().join(", ")),
            })
        }
        /// A named key's value, else the default's name.
        fn or_default<T: Named + Default>(key: &str, value: &Option<String>) -> std::result::Result<T, KeyError> {
            value.as_deref().map_or(Ok(T::default()), |name| parse(key, name))
        }
        let scene = self.scene.ok_or_else(|| err("scene", "is missing".into()))?;
        let output = self.output.ok_or_else(|| err("output", "is missing".into()))?;
        let (width, height) = (self.width.unwrap_or(1280), self.height.unwrap_or(720));
        for (key, side) in [("width", width), ("height", height)] {
            crate::options::check_size(side, 1, crate::options::MAX_SIDE)
                .map_err(|_| err(key, format!("{side} is not between 1 and {}", crate::options::MAX_SIDE.pixels())))?;
        }
        let tolerance = self.tolerance.unwrap_or(Shading::DEFAULT_TOLERANCE);
        if !(tolerance.is_finite() && tolerance >= 0.0) {
            return Err(err("tolerance", format!("{} must be a finite number ≥ 0", crate::error::number(tolerance))));
        }
        let shading = match self.shading.as_deref() {
            Some("auto") => Shading::Auto { tolerance },
            name => Shading::All(
                or_default::<ShadingMethod>("shading", &name.map(str::to_string))
                    .map_err(|e| KeyError { message: format!("{}, auto", e.message), ..e })?,
            ),
        };
        let options = RenderOptions {
            specular: or_default::<SpecularModel>("specular", &self.specular)?,
            shading,
            layout: GBufferLayout {
                position: or_default::<PositionEncoding>("gbuffer-position", &self.gbuffer_position)?,
                normal: or_default::<NormalEncoding>("gbuffer-normal", &self.gbuffer_normal)?,
            },
            culling: or_default::<Culling>("culling", &self.culling)?,
            specialization: if self.specialize.unwrap_or(true) { Specialization::ALL } else { Specialization::NONE },
            read_gbuffer: Default::default(),
        };
        let transfer = or_default::<Transfer>("transfer", &self.transfer)?;
        let exr_compression = or_default::<ExrCompression>("exr-compression", &self.exr_compression)?;
        let times = match (self.time, self.frames) {
            (Some(_), Some(_)) => return Err(err("frames", "a job has either `time` or `frames`".into())),
            (Some(t), None) if !(t.is_finite() && t >= 0.0) => {
                return Err(err("time", format!("{} must be a finite number of seconds >= 0", crate::error::number(t))))
            }
            (Some(t), None) => Times::At(t),
            (None, Some(f)) => {
                let ok =
                    [f.start, f.end, f.fps].iter().all(|v| v.is_finite()) && f.start >= 0.0 && f.end >= f.start && f.fps > 0.0;
                if !ok {
                    return Err(err("frames", "start and end must be finite seconds with 0 <= start <= end, fps > 0".into()));
                }
                if (f.end - f.start) * f.fps >= FrameRange::MAX_FRAMES as f64 {
                    return Err(err("frames", format!("more than {} frames", FrameRange::MAX_FRAMES)));
                }
                Times::Frames(f)
            }
            (None, None) => Times::Rest,
        };
        if self.animation.is_some() && times == Times::Rest {
            return Err(err("animation", "needs `time` or `frames`".into()));
        }
        let animation = self.animation.as_deref().map(AnimationSelection::parse).unwrap_or_default();
        let mut overrides = SceneOverrides {
            lights: self.lights.as_deref().map(|n| parse::<LightSource>("lights", n)).transpose()?,
            ambient: self.ambient,
            background: self.background,
            exposure: self.exposure.unwrap_or(0.0),
            ..SceneOverrides::default()
        };
        for spec in self.light.iter().flatten() {
            overrides.extra_lights.push(spec.parse::<LightSpec>().map_err(|e| err("light", e))?);
        }
        for (key, c) in [("ambient", self.ambient), ("background", self.background)] {
            if c.is_some_and(|c| !c.iter().all(|v| v.is_finite() && *v >= 0.0)) {
                return Err(err(key, "each channel must be finite and >= 0".into()));
            }
        }
        overrides.check().map_err(|e| err("exposure", e.to_string()))?;
        let mut aovs = Vec::new();
        for name in self.aov.iter().flatten() {
            let aov = parse::<Aov>("aov", name)?;
            if !aovs.contains(&aov) {
                aovs.push(aov);
            }
        }
        if let Some(t) = &self.aov_output {
            if aovs.is_empty() {
                return Err(err("aov-output", "is given but `aov` names no AOV".into()));
            }
            if !t.ends_with(".exr") {
                return Err(err("aov-output", format!("{t}: AOVs are written as EXR: end it in .exr")));
            }
        }
        if let Some(scale) = self.depth_png16 {
            if !(scale.is_finite() && scale > 0.0) {
                return Err(err("depth-png16", format!("{} must be a finite scale > 0", crate::error::number(scale))));
            }
        }
        let depth_npy = self.depth_npy.unwrap_or(false);
        for (key, asked) in [("depth-png16", self.depth_png16.is_some()), ("depth-npy", depth_npy)] {
            if asked && !aovs.contains(&Aov::Depth) {
                return Err(err(key, "needs `depth` in `aov`".into()));
            }
        }
        let cameras = match (self.camera, self.orbit) {
            (Some(_), Some(_)) => return Err(err("orbit", "a job has either `camera` or `orbit`".into())),
            (None, Some(o)) if o.count == 0 => return Err(err("orbit", "count must be at least 1".into())),
            (None, Some(o)) if !o.elevation.is_finite() => {
                return Err(err("orbit", format!("elevation {} is not finite", o.elevation)))
            }
            (None, Some(o)) => Cameras::Orbit(o),
            (None, None) => Cameras::Default,
            (Some(CameraSpec::Index(i)), None) => Cameras::Index(i),
            (Some(CameraSpec::Name(n)), None) if n == "all" => Cameras::All,
            (Some(CameraSpec::Name(n)), None) => Cameras::Name(n),
            (Some(CameraSpec::Pose { eye, target, up, yfov }), None) => {
                if eye.iter().chain(&target).chain(&up).any(|c| !c.is_finite()) || eye == target {
                    return Err(err("camera", "eye, target and up must be finite and eye ≠ target".into()));
                }
                if !(yfov > 0.0 && yfov < std::f64::consts::PI) {
                    return Err(err("camera", format!("yfov {} must be between 0 and π radians", crate::error::number(yfov))));
                }
                Cameras::Pose { eye, target, up, yfov }
            }
            (Some(CameraSpec::Random { random }), None) => Cameras::Random(check_random(random).map_err(|m| err("camera", m))?),
        };
        Ok(Job {
            line,
            scene: base.join(scene),
            output: base.join(output),
            cameras,
            width,
            height,
            options,
            transfer,
            times,
            animation,
            overrides,
            aovs,
            aov_output: self.aov_output.map(|t| base.join(t)),
            exr_compression,
            depth_png16: self.depth_png16,
            depth_npy,
            camera_json: self.camera_json.unwrap_or(false),
        })
    }
}

/// What is wrong with one key of a job.
#[derive(Clone, Debug, PartialEq)]
pub struct KeyError {
    pub key: String,
    pub message: String,
}

/// Parses a manifest's text: one job per non-blank line, merged over `defaults`, paths resolved
/// against `base`. The first malformed line is an error naming its line and key.
pub fn parse(text: &str, defaults: &JobSpec, base: &Path, name: &str) -> Result<Vec<Job>> {
    let mut jobs = Vec::new();
    for (i, raw) in text.lines().enumerate() {
        let line = i + 1;
        let raw = raw.trim_start_matches('\u{feff}').trim();
        if raw.is_empty() {
            continue;
        }
        let fail = |key: &str, message: &str| Error::Options(format!("{name} line {line}: `{key}` {message}"));
        let mut deserializer = serde_json::Deserializer::from_str(raw);
        let spec: JobSpec = serde_path_to_error::deserialize(&mut deserializer).map_err(|e| {
            let key = e.path().to_string();
            // serde_json counts lines of the one-line document: keep only the column.
            let message = e.into_inner().to_string();
            let message = match message.rsplit_once(" at line 1 column ") {
                Some((m, column)) => format!("{m} (column {column})"),
                None => message,
            };
            if key == "." {
                Error::Options(format!("{name} line {line}: {message}"))
            } else {
                fail(&key, &message)
            }
        })?;
        let job = spec.or(defaults).resolve(line, base).map_err(|e| fail(&e.key, &e.message))?;
        jobs.push(job);
    }
    Ok(jobs)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn jobs(text: &str) -> Result<Vec<Job>> {
        parse(text, &JobSpec::default(), Path::new("/jobs"), "jobs.jsonl")
    }

    #[test]
    fn a_line_with_defaults_resolves_to_the_render_flags_defaults() {
        let j = &jobs("{\"scene\": \"a.gltf\", \"output\": \"out/{scene}.png\"}\n\n").unwrap()[0];
        assert_eq!(
            (j.line, j.scene.as_path(), j.output.as_path()),
            (1, Path::new("/jobs/a.gltf"), Path::new("/jobs/out/{scene}.png"))
        );
        assert_eq!((j.width, j.height, j.cameras.clone()), (1280, 720, Cameras::Default));
        assert_eq!(j.options.shading, Shading::All(ShadingMethod::Phong));
        assert_eq!(j.options.culling, Culling::TilePass);
    }

    #[test]
    fn defaults_from_the_command_line_and_overrides_from_the_line() {
        let defaults = JobSpec { width: Some(320), height: Some(240), shading: Some("auto".into()), ..Default::default() };
        let text = "{\"scene\": \"/abs/a.glb\", \"output\": \"x.png\", \"height\": 100, \"camera\": \"all\"}";
        let j = &parse(text, &defaults, Path::new("/jobs"), "jobs.jsonl").unwrap()[0];
        assert_eq!((j.width, j.height, j.scene.as_path()), (320, 100, Path::new("/abs/a.glb")));
        assert_eq!(j.cameras, Cameras::All);
        assert_eq!(j.options.shading, Shading::Auto { tolerance: Shading::DEFAULT_TOLERANCE });
    }

    #[test]
    fn a_malformed_line_names_its_line_and_key() {
        let ok = "{\"scene\": \"a.gltf\", \"output\": \"a.png\"}\n";
        let cases = [
            ("{\"scene\": \"a.gltf\", \"output\": \"a.png\", \"width\": \"wide\"}", "line 2: `width`"),
            ("{\"scene\": \"a.gltf\", \"output\": \"a.png\", \"colour\": 1}", "line 2: `colour` unknown field `colour`"),
            ("{\"scene\": \"a.gltf\"}", "line 2: `output` is missing"),
            (
                "{\"scene\": \"a.gltf\", \"output\": \"a.png\", \"shading\": \"smooth\"}",
                "line 2: `shading` 'smooth' is not one of flat, gouraud, phong, forward, auto",
            ),
            (
                "{\"scene\": \"a.gltf\", \"output\": \"a.png\", \"orbit\": {\"count\": 0}}",
                "line 2: `orbit` count must be at least 1",
            ),
            (
                "{\"scene\": \"a.gltf\", \"output\": \"a.png\", \"camera\": {\"eye\": [0,0,1], \"target\": [0,0,1]}}",
                "line 2: `camera`",
            ),
            ("{\"scene\": \"a.gltf\", \"output\": \"a.png\", \"width\": 0}", "line 2: `width`"),
            ("{\"scene\": ", "line 2:"),
            (
                "{\"scene\": \"a.gltf\", \"output\": \"a.exr\", \"exr-compression\": \"lzma\"}",
                "line 2: `exr-compression` 'lzma' is not one of none, rle, zips, zip, piz",
            ),
            (
                "{\"scene\": \"a.gltf\", \"output\": \"a.png\", \"aov\": [\"depth\"], \"depth-png16\": 0}",
                "line 2: `depth-png16` 0 must be a finite scale > 0",
            ),
            ("{\"scene\": \"a.gltf\", \"output\": \"a.png\", \"depth-npy\": true}", "line 2: `depth-npy` needs `depth` in `aov`"),
            (
                "{\"scene\": \"a.gltf\", \"output\": \"a-{camera}.png\", \"camera\": {\"random\": {\"count\": 3, \"seed\": 1, \"radius\": [4, 2], \"elevation\": [0, 0], \"azimuth\": [0, 360], \"yfov\": [40, 40]}}}",
                "line 2: `camera` random: radius [4, 2] must be finite with low ≤ high",
            ),
            (
                "{\"scene\": \"a.gltf\", \"output\": \"a-{camera}.png\", \"camera\": {\"random\": {\"count\": 3, \"seed\": 1, \"elevation\": [0, 0], \"azimuth\": [0, 360], \"yfov\": [40, 40]}}}",
                "line 2: `camera` random: give one of radius",
            ),
            (
                "{\"scene\": \"a.gltf\", \"output\": \"a-{camera}.png\", \"camera\": {\"random\": {\"count\": 3, \"seed\": 1}}}",
                "line 2: `camera` random: missing field `elevation`",
            ),
            (
                "{\"scene\": \"a.gltf\", \"output\": \"a-{camera}.png\", \"camera\": {\"random\": {\"count\": 3, \"seed\": 1, \"radius\": [2, 3], \"elevation\": [0, 0], \"azimuth\": [0, 360], \"yfov\": [40, 180]}}}",
                "line 2: `camera` random: yfov [40, 180] must lie within 0 to 180",
            ),
        ];
        for (line, expected) in cases {
            let e = jobs(&format!("{ok}{line}")).unwrap_err().to_string();
            assert!(e.contains(expected), "{line}: {e}");
            assert!(!e.contains('\n'), "{e}");
        }
    }
}
