//! `illume inspect`: what a glTF file holds and what illume will do with it — meshes and
//! triangles, materials and which of their inputs the lighting equation uses, textures, lights,
//! cameras, animations, and every feature illume ignores with what it does instead.
//!
//! Read from the document (so a file that does not render, e.g. one without a scene, is still
//! described), then loaded as `illume render` would load it: the verdict and the loader's warnings
//! are part of the answer.

use super::accessors::read_scalars;
use super::conventions::{extras_object, label};
use super::extensions::{support, Support};
use super::files::{Buffers, LoadOptions};
use super::gltf_load::{build_with_outcomes, open, read_scene_file, scene_folder};
use super::materials::{slots, Outcome, Slot};
use super::surface::{ColorSpace, Filter, Sampler, Wrap};
use super::textures::{availability, material_slots, source, Availability, TextureSource, Unusable};
use crate::error::{Error, Result};
use gltf::json::validation::Checked;
use gltf::mesh::Mode;
use serde::Serialize;
use std::path::Path;

/// What a scene file holds and what illume does with it.
#[derive(Clone, Debug, Serialize)]
pub struct Inspection {
    /// `asset.generator`, if the file names one.
    pub generator: Option<String>,
    /// The scene that is drawn (the default scene, else the first), and how many the file has.
    pub scene: Option<SceneEntry>,
    pub scenes: usize,
    /// Whether `illume render` loads the file, and the loaded scene's size, or its error.
    pub render: Verdict,
    pub meshes: Vec<MeshEntry>,
    pub materials: Vec<MaterialEntry>,
    pub textures: Vec<TextureEntry>,
    pub lights: Vec<LightEntry>,
    /// What lights the drawn scene: "scene" (its own lights) or the line saying it has none.
    pub lighting: String,
    pub cameras: Vec<CameraEntry>,
    pub animations: Vec<AnimationEntry>,
    /// Every feature of the file illume does not apply, with what it does instead.
    pub ignored: Vec<Ignored>,
    /// The loader's warnings (what is drawn differently from the file), as `render` prints them.
    pub warnings: Vec<String>,
}

#[derive(Clone, Debug, Serialize)]
pub struct SceneEntry {
    pub index: usize,
    pub name: Option<String>,
}

#[derive(Clone, Debug, Serialize)]
pub struct Verdict {
    pub loads: bool,
    /// The one-line error when it does not.
    pub error: Option<String>,
    /// Triangles and vertices drawn (every mesh instance, after strips and fans are expanded).
    pub triangles: usize,
    pub vertices: usize,
    /// The drawn vertices' world-space bounds, [min, max]: those of the posed (skinned, morphed)
    /// meshes, which the default camera frames. None when nothing is drawn.
    pub bounds: Option<[[f64; 3]; 2]>,
}

#[derive(Clone, Debug, Serialize)]
pub struct MeshEntry {
    pub index: usize,
    pub name: Option<String>,
    pub primitives: usize,
    /// Triangles of one instance, from the accessor counts (points and lines count none).
    pub triangles: usize,
    /// How many nodes of the drawn scene instance it.
    pub instances: usize,
}

#[derive(Clone, Debug, Serialize)]
pub struct MaterialEntry {
    pub index: usize,
    pub name: Option<String>,
    /// The inputs the lighting equation takes from it ("baseColorFactor rgb → kd, ka", ...).
    pub used: Vec<String>,
    /// Its inputs illume does not apply.
    pub ignored: Vec<String>,
}

/// What became of a texture's image.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum TextureStatus {
    /// Decoded: a drawn material reads it.
    Decoded,
    /// The image is embedded, or its file is there, but no drawn material uses the texture (or
    /// the file does not load), so it was not decoded.
    Present,
    /// There is an image illume does not decode (KTX2, WebP, a broken PNG, ...): the material's
    /// factors are used.
    Fallback,
    /// No image, or its file cannot be read: the material's factors are used.
    Missing,
}

impl TextureStatus {
    pub fn name(self) -> &'static str {
        match self {
            TextureStatus::Decoded => "decoded",
            TextureStatus::Present => "present",
            TextureStatus::Fallback => "fallback",
            TextureStatus::Missing => "missing",
        }
    }
}

#[derive(Clone, Debug, Serialize)]
pub struct TextureEntry {
    pub index: usize,
    pub name: Option<String>,
    pub status: TextureStatus,
    /// Where the image is and what it decoded to ("image 0, a data URI; 64×32, sRGB; wrap ..."),
    /// or why it cannot be used.
    pub detail: String,
    /// For a decoded texture: its size, the colour spaces it is read in, its sampler.
    pub decoded: Option<DecodedTexture>,
}

#[derive(Clone, Debug, Serialize)]
pub struct DecodedTexture {
    pub width: u32,
    pub height: u32,
    /// "sRGB" (base colour, emissive) and/or "linear" (normal map).
    pub color_spaces: Vec<&'static str>,
    /// "wrap REPEAT/CLAMP_TO_EDGE, mag LINEAR, min LINEAR, mipmaps LINEAR".
    pub sampler: String,
}

#[derive(Clone, Debug, Serialize)]
pub struct LightEntry {
    pub index: usize,
    pub name: Option<String>,
    /// "directional", "point", "spot", or the unknown type as written (skipped).
    pub kind: String,
    /// How many nodes of the drawn scene carry it.
    pub instances: usize,
}

#[derive(Clone, Debug, Serialize)]
pub struct CameraEntry {
    pub index: usize,
    pub name: Option<String>,
    /// "perspective", "orthographic", or "unknown" (skipped).
    pub kind: String,
}

#[derive(Clone, Debug, Serialize)]
pub struct AnimationEntry {
    pub index: usize,
    pub name: Option<String>,
    pub channels: usize,
    /// The last key time of its samplers, in seconds (None if no key times can be read).
    pub duration: Option<f64>,
}

#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct Ignored {
    pub feature: String,
    pub instead: String,
}

/// What illume does with a scene's animations (skins and morph targets are always applied: at
/// the rest pose, or at the sampled time).
const REST_POSE: &str = "applied with --time SECONDS (--animation picks one); without it the scene is drawn at its rest pose";
/// What lights a scene that has no light of its own.
pub const NO_LIGHTS: &str = "none: the default rig will be used";

/// Inspects the scene file at `path` under `options` (path policy, size cap). Only a file that
/// cannot be parsed at all is an error; a file that does not render is described, with its error.
pub fn inspect(path: &Path, options: &LoadOptions) -> Result<Inspection> {
    let bytes = read_scene_file(path, options)?;
    inspect_slice(&bytes, scene_folder(path), options).map_err(|message| Error::scene(path, message))
}

/// [`inspect`] of a file's bytes, its external files resolved in `folder`.
pub fn inspect_slice(bytes: &[u8], folder: &Path, options: &LoadOptions) -> Result<Inspection, String> {
    let (document, buffers) = open(bytes, folder, options)?;
    let mut outcomes = Vec::new();
    let loaded = build_with_outcomes(&document, &buffers, options, &mut outcomes);
    Ok(describe(&document, &buffers, loaded, &outcomes))
}

fn describe(
    document: &gltf::Document,
    buffers: &Buffers,
    loaded: Result<super::Scene, String>,
    outcomes: &[Option<Outcome>],
) -> Inspection {
    let root = document.as_json();
    let drawn = document.default_scene().or_else(|| document.scenes().next());
    // Instances per mesh, light and camera in the drawn scene (each node reached once per path).
    let (mut mesh_uses, mut light_uses) = (vec![0; root.meshes.len()], vec![0; lights_of(root).len()]);
    if let Some(scene) = &drawn {
        let mut stack: Vec<gltf::Node> = scene.nodes().collect();
        let mut visited = 0usize;
        // Bounded like the loader's traversal: a file with a cycle does not load anyway.
        while let Some(node) = stack.pop() {
            visited += 1;
            if visited > 1 << 20 {
                break;
            }
            if let Some(m) = node.mesh() {
                mesh_uses[m.index()] += 1;
            }
            if let Some(l) = node.light().and_then(|l| light_uses.get_mut(l.index())) {
                *l += 1;
            }
            stack.extend(node.children());
        }
    }
    let render = match &loaded {
        Ok(s) => Verdict {
            loads: true,
            error: None,
            triangles: s.indices.len() / 3,
            vertices: s.vertices.len(),
            bounds: s.bounds().map(|(lo, hi)| [lo.to_array(), hi.to_array()]),
        },
        Err(e) => Verdict { loads: false, error: Some(e.clone()), triangles: 0, vertices: 0, bounds: None },
    };
    let lighting = match &loaded {
        Ok(s) if !s.lights.is_empty() => "scene".to_owned(),
        _ => NO_LIGHTS.to_owned(),
    };
    Inspection {
        generator: root.asset.generator.clone(),
        scene: drawn.as_ref().map(|s| SceneEntry { index: s.index(), name: s.name().map(String::from) }),
        scenes: root.scenes.len(),
        render,
        meshes: document
            .meshes()
            .map(|m| MeshEntry {
                index: m.index(),
                name: m.name().map(String::from),
                primitives: m.primitives().len(),
                triangles: m.primitives().map(|p| triangles(&p)).sum(),
                instances: mesh_uses[m.index()],
            })
            .collect(),
        materials: root
            .materials
            .iter()
            .enumerate()
            .map(|(i, m)| material(document, i, m, loaded.as_ref().ok().and_then(|s| s.materials.get(i))))
            .collect(),
        textures: (0..root.textures.len())
            .map(|t| texture(document, buffers, t, outcomes.get(t).cloned().flatten(), loaded.as_ref().ok()))
            .collect(),
        lights: lights_of(root)
            .iter()
            .enumerate()
            .map(|(i, l)| LightEntry {
                index: i,
                name: l.name.clone(),
                kind: match &l.type_ {
                    Checked::Valid(t) => format!("{t:?}").to_lowercase(),
                    Checked::Invalid => "unknown (skipped)".into(),
                },
                instances: light_uses[i],
            })
            .collect(),
        lighting,
        cameras: root
            .cameras
            .iter()
            .enumerate()
            .map(|(i, c)| CameraEntry {
                index: i,
                name: c.name.clone(),
                kind: match &c.type_ {
                    Checked::Valid(t) => format!("{t:?}").to_lowercase(),
                    Checked::Invalid => "unknown (skipped)".into(),
                },
            })
            .collect(),
        animations: document
            .animations()
            .map(|a| AnimationEntry {
                index: a.index(),
                name: a.name().map(String::from),
                channels: a.channels().count(),
                duration: duration(&a, buffers),
            })
            .collect(),
        ignored: ignored(document, drawn.as_ref()),
        warnings: loaded.map(|s| s.warnings).unwrap_or_default(),
    }
}

fn lights_of(root: &gltf::json::Root) -> &[gltf::json::extensions::scene::khr_lights_punctual::Light] {
    root.extensions.as_ref().and_then(|e| e.khr_lights_punctual.as_ref()).map_or(&[], |l| &l.lights)
}

/// Triangles one primitive draws, from its accessor counts.
fn triangles(p: &gltf::Primitive<'_>) -> usize {
    let n = p.indices().or_else(|| p.get(&gltf::Semantic::Positions)).map_or(0, |a| a.count());
    match p.mode() {
        Mode::Triangles => n / 3,
        Mode::TriangleStrip | Mode::TriangleFan => n.saturating_sub(2),
        _ => 0,
    }
}

/// The last key time of an animation's samplers: the input accessors' `max` if given, else read.
fn duration(animation: &gltf::Animation<'_>, buffers: &Buffers) -> Option<f64> {
    let mut last: Option<f64> = None;
    for sampler in animation.samplers() {
        let input = sampler.input();
        let from_max = input.max().and_then(|m| m.as_array()?.first()?.as_f64());
        let t = from_max.or_else(|| {
            let what = format!("the key times of animation {}", animation.index());
            read_scalars(&input, buffers, &what).ok()?.into_iter().map(f64::from).reduce(f64::max)
        });
        if let Some(t) = t.filter(|t| t.is_finite()) {
            last = Some(last.map_or(t, |l| l.max(t)));
        }
    }
    last
}

/// The inputs of material `i` illume uses and those it ignores (the extras override the PBR
/// parameters: docs/scene-conventions.md). `loaded`: the material as the scene loaded it (which
/// textures could be used), None when the file does not load.
fn material(document: &gltf::Document, i: usize, m: &gltf::json::Material, loaded: Option<&super::Material>) -> MaterialEntry {
    use gltf::json::material::AlphaMode as Mode;
    let pbr = &m.pbr_metallic_roughness;
    let owner = label("material", i, m.name.as_deref());
    let extras = extras_object(&m.extras, &owner).ok().flatten().unwrap_or_default();
    let has = |k: &str| extras.contains_key(k);
    let mut used = Vec::new();
    let mut ignored = Vec::new();
    // ka follows kd (whichever gives kd) unless extras.ka is given.
    match (has("kd"), has("ka")) {
        (false, false) => used.push("baseColorFactor rgb → kd, ka".into()),
        (false, true) => used.push("baseColorFactor rgb → kd".into()),
        (true, _) => ignored.push("baseColorFactor rgb (extras.kd is used)".into()),
    }
    let specular = m.extensions.as_ref().and_then(|e| e.specular.as_ref()).is_some();
    if !has("ks") {
        used.push(if specular { "KHR_materials_specular → ks" } else { "ks from the dielectric F0 0.04" }.into());
    }
    if !has("shininess") {
        used.push("roughnessFactor → shininess".into());
    }
    used.extend(["kd", "ka", "ks", "shininess"].iter().filter(|k| has(k)).map(|k| format!("extras.{k}")));
    if m.double_sided {
        used.push("doubleSided".into());
    }
    ignored.push("metallicFactor (ks from the dielectric F0 0.04)".to_owned());
    let multiplies = if has("ka") { "kd" } else { "kd, ka" };
    match m.alpha_mode {
        Checked::Valid(Mode::Mask) => {
            used.push(format!("alphaMode MASK (cutoff {})", m.alpha_cutoff.map_or(0.5, |c| c.0)));
            used.push("baseColorFactor alpha".into());
        }
        Checked::Valid(Mode::Blend) => {
            used.push("alphaMode BLEND (blended over the opaque image, mesh by mesh back to front)".into());
            used.push("baseColorFactor alpha".into());
        }
        _ if pbr.base_color_factor.0[3] < 1.0 => ignored.push("baseColorFactor alpha (alphaMode OPAQUE)".into()),
        _ => {}
    }
    if m.emissive_factor.0.iter().any(|&e| e > 0.0) {
        let strength = m.extensions.as_ref().and_then(|e| e.emissive_strength.as_ref()).is_some();
        used.push(if strength { "emissiveFactor × KHR_materials_emissive_strength → ke" } else { "emissiveFactor → ke" }.into());
    }
    let colours = document
        .meshes()
        .flat_map(|mesh| mesh.primitives())
        .any(|p| p.material().index() == Some(i) && p.get(&gltf::Semantic::Colors(0)).is_some());
    if colours {
        used.push(format!("COLOR_0 (vertex colours) → {multiplies}, alpha"));
    }
    let inputs = loaded.map(|l| &l.inputs);
    for use_ in slots(m, &owner).unwrap_or_default() {
        let applied = match use_.slot {
            Slot::BaseColor => inputs.and_then(|x| x.base_color),
            Slot::Emissive => inputs.and_then(|x| x.emissive),
            Slot::Normal => inputs.and_then(|x| x.normal.map(|(r, _)| r)),
        };
        let what = match use_.slot {
            Slot::BaseColor => format!("→ {multiplies}, alpha"),
            Slot::Emissive => "→ ke".into(),
            Slot::Normal => format!("(scale {}) → the Phong-path normal", use_.scale),
        };
        let transformed = if use_.transform == glam::DMat3::IDENTITY { "" } else { ", KHR_texture_transform" };
        let name = format!("{} (texture {}, TEXCOORD_{}{transformed})", use_.slot.name(), use_.texture, use_.tex_coord);
        match applied {
            Some(_) => used.push(format!("{name} {what}")),
            None if loaded.is_some() => ignored.push(format!("{name} (not usable: the factors are used; see the warnings)")),
            None => ignored.push(format!("{name} (the file does not load)")),
        }
    }
    for (slot, t) in material_slots(m) {
        if matches!(slot, "metallicRoughnessTexture" | "occlusionTexture") {
            ignored.push(format!("{slot} (texture {t}; not used: Blinn-Phong has no such term)"));
        }
    }
    MaterialEntry { index: i, name: m.name.clone(), used, ignored }
}

fn texture(
    document: &gltf::Document,
    buffers: &Buffers,
    t: usize,
    outcome: Option<Outcome>,
    loaded: Option<&super::Scene>,
) -> TextureEntry {
    let root = document.as_json();
    let name = root.textures[t].name.clone();
    let place = match source(document, t) {
        TextureSource::Image(i) => image_place(document, i),
        _ => String::new(),
    };
    let (status, detail, decoded) = match outcome {
        Some(Outcome::Decoded { width, height, entries }) => {
            let textures: Vec<&super::Texture> = entries.iter().filter_map(|&e| loaded?.textures.get(e as usize)).collect();
            let color_spaces = textures
                .iter()
                .map(|x| match x.color_space {
                    ColorSpace::Srgb => "sRGB",
                    ColorSpace::Linear => "linear",
                })
                .collect::<Vec<_>>();
            let sampler = textures.first().map(|x| sampler_text(&x.sampler)).unwrap_or_default();
            let detail = format!("{place}; {width}×{height}, {}; {sampler}", color_spaces.join(" and "));
            (TextureStatus::Decoded, detail, Some(DecodedTexture { width, height, color_spaces, sampler }))
        }
        Some(Outcome::Unusable(Unusable::Fallback(why))) => (TextureStatus::Fallback, why, None),
        Some(Outcome::Unusable(Unusable::Missing(why))) => (TextureStatus::Missing, why, None),
        None => match (availability(document, buffers, t), source(document, t)) {
            (Availability::Present, _) => {
                (TextureStatus::Present, format!("{place}; not decoded: no drawn material uses it"), None)
            }
            (Availability::Unusable(why), TextureSource::Extension { .. }) => (TextureStatus::Fallback, why, None),
            (Availability::Unusable(why), _) => (TextureStatus::Missing, why, None),
        },
    };
    TextureEntry { index: t, name, status, detail, decoded }
}

/// "wrap REPEAT/CLAMP_TO_EDGE, mag LINEAR, min LINEAR, mipmaps LINEAR" (glTF's names).
fn sampler_text(s: &Sampler) -> String {
    let wrap = |w: Wrap| match w {
        Wrap::Repeat => "REPEAT",
        Wrap::MirroredRepeat => "MIRRORED_REPEAT",
        Wrap::ClampToEdge => "CLAMP_TO_EDGE",
    };
    let filter = |f: Filter| match f {
        Filter::Nearest => "NEAREST",
        Filter::Linear => "LINEAR",
    };
    let mipmaps = s.mipmap.map_or("none", filter);
    format!("wrap {}/{}, mag {}, min {}, mipmaps {mipmaps}", wrap(s.wrap_s), wrap(s.wrap_t), filter(s.mag), filter(s.min))
}

/// Where image `i` is: "image 2, file 'a.png'", "image 2, embedded (buffer view 3)".
fn image_place(document: &gltf::Document, i: usize) -> String {
    match super::textures::image_source(document, i) {
        Ok(gltf::image::Source::Uri { uri, .. }) if uri.starts_with("data:") => format!("image {i}, a data URI"),
        Ok(gltf::image::Source::Uri { uri, .. }) => format!("image {i}, file '{}'", super::printable(uri)),
        Ok(gltf::image::Source::View { view, .. }) => format!("image {i}, embedded (buffer view {})", view.index()),
        Err(_) => format!("image {i}"),
    }
}

/// Every feature of the document illume does not apply, with what it does instead.
fn ignored(document: &gltf::Document, drawn: Option<&gltf::Scene<'_>>) -> Vec<Ignored> {
    let root = document.as_json();
    let mut out = Vec::new();
    let mut add = |feature: String, instead: &str| out.push(Ignored { feature, instead: instead.to_owned() });
    for e in &root.extensions_used {
        match support(e) {
            Some(Support::Used) => {}
            Some(s) => add(super::printable(e).into_owned(), s.instead()),
            None => add(super::printable(e).into_owned(), "unknown to illume: ignored"),
        }
    }
    let pbr_only = |m: &gltf::json::Material| {
        material_slots(m).iter().any(|(slot, _)| matches!(*slot, "metallicRoughnessTexture" | "occlusionTexture"))
    };
    if root.materials.iter().any(pbr_only) {
        add("metallicRoughnessTexture and occlusionTexture".into(), "not used (Blinn-Phong has no such term)");
    }
    let mut attributes = std::collections::BTreeSet::new();
    for mesh in &root.meshes {
        for p in &mesh.primitives {
            for semantic in p.attributes.keys() {
                if let Checked::Valid(s) = semantic {
                    use gltf::json::mesh::Semantic as S;
                    let read = matches!(
                        s,
                        S::Positions
                            | S::Normals
                            | S::Tangents
                            | S::Colors(0)
                            | S::TexCoords(0 | 1)
                            | S::Joints(_)
                            | S::Weights(_)
                    );
                    if !read {
                        attributes.insert(s.to_string());
                    }
                }
            }
        }
    }
    if !attributes.is_empty() {
        let list: Vec<String> = attributes.into_iter().collect();
        add(
            format!("vertex attributes {}", list.join(", ")),
            "not used: POSITION, NORMAL, TANGENT, TEXCOORD_0/1, COLOR_0, JOINTS_n and WEIGHTS_n are",
        );
    }
    if !root.animations.is_empty() {
        add(format!("animations ({})", root.animations.len()), REST_POSE);
    }
    if let Some(scene) = drawn.filter(|_| root.scenes.len() > 1) {
        add(
            format!("scenes other than scene {} ({} more)", scene.index(), root.scenes.len() - 1),
            "only the default scene is drawn",
        );
    }
    let points_lines = document
        .meshes()
        .flat_map(|m| m.primitives())
        .filter(|p| !matches!(p.mode(), Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan))
        .count();
    if points_lines > 0 {
        add(format!("point and line primitives ({points_lines})"), "not supported: the file does not render");
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_file_without_a_scene_is_described_not_refused() {
        let json = br#"{"asset": {"version": "2.0", "generator": "hand"}, "materials": [{"alphaMode": "BLEND", "emissiveFactor": [1, 0, 0]}]}"#;
        let i = inspect_slice(json, Path::new("."), &LoadOptions::default()).unwrap();
        assert!(!i.render.loads && i.render.error.as_deref().is_some_and(|e| e.contains("no scene")), "{:?}", i.render);
        assert_eq!(i.generator.as_deref(), Some("hand"));
        assert_eq!(i.lighting, NO_LIGHTS);
        let m = &i.materials[0];
        assert!(m.used.iter().any(|x| x.starts_with("alphaMode BLEND")), "{m:?}");
        assert!(m.used.iter().any(|x| x == "emissiveFactor → ke"), "{m:?}");
        assert!(!i.ignored.iter().any(|x| x.feature.contains("alphaMode")), "{:?}", i.ignored);
        assert!(inspect_slice(b"not json", Path::new("."), &LoadOptions::default()).is_err());
    }
}
