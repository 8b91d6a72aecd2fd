//! A material's textures: which glTF texture each slot reads (base colour, emissive, normal map),
//! through which TEXCOORD set and KHR_texture_transform, and the scene's texture table, where each
//! (glTF texture, colour space) pair is decoded once. The factors, alpha mode and emission are
//! [`super::conventions`]'.

use super::budgets::{self, ImageCost};
use super::conventions::label;
use super::files::{Buffers, ImagePolicy};
use super::images::DecodeLimits;
use super::surface::{ColorSpace, Sampler, Texture, TextureRef};
use super::textures::{self, Unusable};
use super::Material;
use glam::{DMat3, DVec2, DVec3};
use serde_json::Value;
use std::collections::HashMap;

/// The texture slots illume draws, with the colour space glTF gives their texels.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Slot {
    BaseColor,
    Emissive,
    Normal,
}

impl Slot {
    pub(crate) fn name(self) -> &'static str {
        match self {
            Slot::BaseColor => "baseColorTexture",
            Slot::Emissive => "emissiveTexture",
            Slot::Normal => "normalTexture",
        }
    }

    /// Colour textures are sRGB encoded, data textures (normal maps) linear (glTF 2.0 §3.9).
    pub(crate) fn color_space(self) -> ColorSpace {
        match self {
            Slot::BaseColor | Slot::Emissive => ColorSpace::Srgb,
            Slot::Normal => ColorSpace::Linear,
        }
    }
}

/// One texture slot as the file writes it.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct SlotUse {
    pub slot: Slot,
    /// The glTF texture index.
    pub texture: usize,
    /// TEXCOORD set: `texCoord`, or KHR_texture_transform's override.
    pub tex_coord: u32,
    pub transform: DMat3,
    /// normalTexture's `scale` (1 for the other slots).
    pub scale: f64,
}

/// The slots of glTF material `m` that name a texture, in the order base colour, emissive, normal.
pub(crate) fn slots(m: &gltf::json::Material, owner: &str) -> Result<Vec<SlotUse>, String> {
    let info = |slot: Slot, i: &gltf::json::texture::Info| {
        slot_use(slot, i.index.value(), i.tex_coord, 1.0, i.extensions.as_ref().map(|e| &e.others), owner)
    };
    let mut out = Vec::new();
    if let Some(i) = &m.pbr_metallic_roughness.base_color_texture {
        out.push(info(Slot::BaseColor, i)?);
    }
    if let Some(i) = &m.emissive_texture {
        out.push(info(Slot::Emissive, i)?);
    }
    if let Some(n) = &m.normal_texture {
        let scale = f64::from(n.scale);
        if !(scale as f32).is_finite() {
            return Err(format!("{owner}: normalTexture scale must be finite"));
        }
        out.push(slot_use(Slot::Normal, n.index.value(), n.tex_coord, scale, n.extensions.as_ref().map(|e| &e.others), owner)?);
    }
    Ok(out)
}

fn slot_use(
    slot: Slot,
    texture: usize,
    tex_coord: u32,
    scale: f64,
    extensions: Option<&serde_json::Map<String, Value>>,
    owner: &str,
) -> Result<SlotUse, String> {
    let what = format!("{owner}: {} KHR_texture_transform", slot.name());
    let (transform, override_set) = match extensions.and_then(|e| e.get("KHR_texture_transform")) {
        Some(ext) => texture_transform(ext, &what)?,
        None => (DMat3::IDENTITY, None),
    };
    Ok(SlotUse { slot, texture, tex_coord: override_set.unwrap_or(tex_coord), transform, scale })
}

/// KHR_texture_transform's object as (matrix, texCoord override). Defaults: offset (0, 0),
/// rotation 0, scale (1, 1), no override; a value of the wrong type is an error naming it.
pub(crate) fn texture_transform(ext: &Value, what: &str) -> Result<(DMat3, Option<u32>), String> {
    let pair = |key: &str, default: DVec2| -> Result<DVec2, String> {
        let Some(v) = ext.get(key) else { return Ok(default) };
        let bad = || format!("{what}: {key} must be an array of 2 finite numbers");
        let a = v.as_array().filter(|a| a.len() == 2).ok_or_else(bad)?;
        let x: Vec<f64> =
            a.iter().map(|x| x.as_f64().filter(|x| (*x as f32).is_finite()).ok_or_else(bad)).collect::<Result<_, _>>()?;
        Ok(DVec2::new(x[0], x[1]))
    };
    let offset = pair("offset", DVec2::ZERO)?;
    let scale = pair("scale", DVec2::ONE)?;
    let rotation = match ext.get("rotation") {
        None => 0.0,
        Some(v) => {
            v.as_f64().filter(|x| (*x as f32).is_finite()).ok_or_else(|| format!("{what}: rotation must be a finite number"))?
        }
    };
    let tex_coord = match ext.get("texCoord") {
        None => None,
        Some(v) => Some(
            v.as_u64().and_then(|x| u32::try_from(x).ok()).ok_or_else(|| format!("{what}: texCoord must be an integer >= 0"))?,
        ),
    };
    Ok((transform_matrix(offset, rotation, scale), tex_coord))
}

/// KHR_texture_transform's uv' = T · R · S · (u, v, 1). The rotation is the one the extension's
/// worked example and its implementations use: u' = cos·u + sin·v, v' = −sin·u + cos·v (counter-
/// clockwise in glTF's uv space, whose v axis points down). The spec's GLSL listing writes the
/// transpose, a known erratum that contradicts its own example ("offset [0, 1], rotation π/2,
/// scale 0.5: the lower left quadrant, rotated clockwise"), which the unit test checks.
pub fn transform_matrix(offset: DVec2, rotation: f64, scale: DVec2) -> DMat3 {
    let (s, c) = rotation.sin_cos();
    let t = DMat3::from_cols(DVec3::X, DVec3::Y, DVec3::new(offset.x, offset.y, 1.0));
    let r = DMat3::from_cols(DVec3::new(c, -s, 0.0), DVec3::new(s, c, 0.0), DVec3::Z);
    let s = DMat3::from_diagonal(DVec3::new(scale.x, scale.y, 1.0));
    t * r * s
}

/// What became of one glTF texture in the load (for `illume inspect`).
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum Outcome {
    /// Decoded: the scene textures made from it (one per colour space it is read in).
    Decoded { width: u32, height: u32, entries: Vec<u32> },
    /// Not used: the material's factors are.
    Unusable(Unusable),
}

/// A decoded image: width, height, RGBA8 texels.
pub(crate) type Decoded = (u32, u32, Vec<u8>);

/// The scene's textures: each (image, colour space, sampler) once, however many glTF textures
/// name it, and each image decoded once, however many textures read it.
pub(crate) struct TextureTable<'d> {
    document: &'d gltf::Document,
    buffers: &'d Buffers,
    policy: ImagePolicy,
    /// [`LoadOptions::max_texture_pixels`](super::LoadOptions::max_texture_pixels).
    max_pixels: u64,
    /// The scene's textures; their pixels are filled in by [`TextureTable::finish`].
    textures: Vec<Texture>,
    /// The image each of `textures` holds.
    image_of: Vec<usize>,
    /// (glTF texture, colour space) → scene texture.
    entries: HashMap<(usize, ColorSpace), u32>,
    /// (image, colour space, sampler) → scene texture: what the GPU is given, once.
    shared: HashMap<(usize, ColorSpace, Sampler), u32>,
    /// Per image: its decoded pixels or why not.
    images: HashMap<usize, Result<Decoded, Unusable>>,
    /// Per glTF texture a drawn material reads: its image's size or why it is not used.
    tried: HashMap<usize, Result<(u32, u32), Unusable>>,
    /// The warnings, each unusable texture named once.
    pub warnings: Vec<String>,
    /// The texture uses left unbound because the scene already has [`MAX_SCENE_TEXTURES`].
    pub over_limit: Vec<String>,
}

/// How many textures a scene uploads: MAX_TEXTURES less the white texel kept for "no texture". Beyond it, a material slot keeps its factors (one warning, or under `--strict`
/// an error), so that a scene with many textures still renders.
pub const MAX_SCENE_TEXTURES: usize = crate::gpu::interface::MAX_TEXTURES as usize - 1;

impl<'d> TextureTable<'d> {
    pub(crate) fn new(document: &'d gltf::Document, buffers: &'d Buffers, policy: ImagePolicy, max_pixels: u64) -> Self {
        TextureTable {
            document,
            buffers,
            policy,
            max_pixels,
            textures: Vec::new(),
            image_of: Vec::new(),
            entries: HashMap::new(),
            shared: HashMap::new(),
            images: HashMap::new(),
            tried: HashMap::new(),
            warnings: Vec::new(),
            over_limit: Vec::new(),
        }
    }

    /// Checks the pixels the textures of the `drawn` materials will decode to against the texture
    /// budget, from the images' headers, before any is decoded. Every (image, colour space,
    /// sampler) a slot reads counts (also those past [`MAX_SCENE_TEXTURES`], which are not
    /// decoded); an image whose header cannot be read, or that is over the per-image limit, is not
    /// decoded either, and is the slot's warning when it is resolved.
    pub(crate) fn plan(&self, drawn: &[bool]) -> Result<(), String> {
        let root = self.document.as_json();
        let mut keys: Vec<(usize, ColorSpace, Sampler)> = Vec::new();
        for (_, json) in root.materials.iter().enumerate().filter(|(m, _)| drawn.get(*m).copied().unwrap_or(false)) {
            // A material whose slots are malformed is resolve's error.
            let Ok(uses) = slots(json, "") else { continue };
            for use_ in uses.iter().filter(|u| u.tex_coord <= 1) {
                let Ok(image) = textures::image_of(self.document, use_.texture) else { continue };
                let key = (image, use_.slot.color_space(), textures::sampler(self.document, use_.texture));
                if !keys.contains(&key) {
                    keys.push(key);
                }
            }
        }
        let limits = DecodeLimits::default();
        let mut costs: Vec<ImageCost> = Vec::new();
        let mut images: Vec<usize> = keys.iter().map(|k| k.0).collect();
        images.sort_unstable();
        images.dedup();
        for i in images {
            let Ok(bytes) = textures::image_bytes(self.document, self.buffers, i) else { continue };
            let Ok((width, height)) = super::images::dimensions(&bytes) else { continue };
            if width > limits.max_side || height > limits.max_side {
                continue;
            }
            let copies = keys.iter().filter(|k| k.0 == i).count() as u64;
            costs.push(ImageCost { name: textures::image_label(self.document, i), width, height, copies });
        }
        budgets::textures(&costs, self.max_pixels)
    }

    /// The one warning for the texture uses beyond [`MAX_SCENE_TEXTURES`], if there were any.
    pub(crate) fn over_limit_warning(&self) -> Option<String> {
        let (first, n) = (self.over_limit.first()?, self.over_limit.len());
        let more = if n > 1 { format!(" and {} more", n - 1) } else { String::new() };
        Some(format!(
            "{first}{more}: not bound (a scene binds at most {MAX_SCENE_TEXTURES} textures): the materials' factors are used"
        ))
    }

    /// What became of each glTF texture a drawn material uses (None for the others).
    pub(crate) fn outcomes(&self) -> Vec<Option<Outcome>> {
        let n = self.document.as_json().textures.len();
        (0..n)
            .map(|t| {
                Some(match self.tried.get(&t)? {
                    Ok((width, height)) => {
                        let mut entries: Vec<u32> =
                            self.entries.iter().filter(|((tt, _), _)| *tt == t).map(|(_, &e)| e).collect();
                        entries.sort_unstable();
                        entries.dedup();
                        Outcome::Decoded { width: *width, height: *height, entries }
                    }
                    Err(why) => Outcome::Unusable(why.clone()),
                })
            })
            .collect()
    }

    /// The scene's textures with their pixels: each decoded image moved into the last texture
    /// that holds it and copied into the others, so no image is held twice on the way.
    pub(crate) fn finish(&mut self) -> Vec<Texture> {
        let mut textures = std::mem::take(&mut self.textures);
        let mut last: HashMap<usize, usize> = HashMap::new();
        for (e, &i) in self.image_of.iter().enumerate() {
            last.insert(i, e);
        }
        for (e, texture) in textures.iter_mut().enumerate() {
            let i = self.image_of[e];
            if let Some(Ok((_, _, pixels))) = self.images.get_mut(&i) {
                texture.pixels = if last[&i] == e { std::mem::take(pixels) } else { pixels.clone() };
            }
        }
        textures
    }

    /// Records that texture `t` is not used (`why`): its warning the first time, or under
    /// `--strict` the error.
    fn refuse(&mut self, t: usize, owner: &str, why: Unusable) -> Result<Option<u32>, String> {
        let line = textures::unusable(owner, why.why(), self.policy)?;
        if !self.tried.contains_key(&t) {
            self.warnings.push(line);
            self.tried.insert(t, Err(why));
        }
        Ok(None)
    }

    /// The scene texture for `use_` of material `m`, decoding its image on first use; None (with a
    /// warning, or under `--strict` an error) when it cannot be used.
    fn get(&mut self, use_: &SlotUse, m: usize) -> Result<Option<u32>, String> {
        let owner = textures::owner(self.document, use_.texture, use_.slot.name(), m);
        if use_.tex_coord > 1 {
            let why = format!("texCoord {} is not read (illume reads TEXCOORD_0 and TEXCOORD_1)", use_.tex_coord);
            self.warnings.push(textures::unusable(&owner, &why, self.policy)?);
            return Ok(None);
        }
        let key = (use_.texture, use_.slot.color_space());
        if let Some(&e) = self.entries.get(&key) {
            return Ok(Some(e));
        }
        let (document, buffers) = (self.document, self.buffers);
        let image = match textures::image_of(document, use_.texture) {
            Ok(i) => i,
            Err(why) => return self.refuse(use_.texture, &owner, why),
        };
        let sampler = textures::sampler(document, use_.texture);
        if let Some(&e) = self.shared.get(&(image, key.1, sampler)) {
            let size = (self.textures[e as usize].width, self.textures[e as usize].height);
            self.tried.insert(use_.texture, Ok(size));
            self.entries.insert(key, e);
            return Ok(Some(e));
        }
        // Checked before decoding: an image that cannot be bound is not decoded.
        if self.textures.len() == MAX_SCENE_TEXTURES {
            let why = format!("the scene already binds {MAX_SCENE_TEXTURES} textures, the most it can");
            textures::unusable(&owner, &why, self.policy)?;
            self.over_limit.push(owner);
            return Ok(None);
        }
        let decoded =
            self.images.entry(image).or_insert_with(|| textures::decode(document, buffers, image, DecodeLimits::default()));
        let (width, height) = match decoded {
            Ok((w, h, _)) => (*w, *h),
            Err(why) => {
                let why = why.clone();
                return self.refuse(use_.texture, &owner, why);
            }
        };
        let root = document.as_json();
        let name = label("texture", use_.texture, root.textures.get(use_.texture).and_then(|t| t.name.as_deref()));
        self.textures.push(Texture { name, width, height, pixels: Vec::new(), color_space: key.1, sampler });
        self.image_of.push(image);
        let e = self.textures.len() as u32 - 1;
        self.entries.insert(key, e);
        self.shared.insert((image, key.1, sampler), e);
        self.tried.insert(use_.texture, Ok((width, height)));
        Ok(Some(e))
    }
}

/// Fills `material`'s texture slots (glTF material `m`) from the table; a slot whose texture cannot
/// be used stays empty (the factors are drawn), with the table's warning.
pub(crate) fn resolve(
    json: &gltf::json::Material,
    m: usize,
    material: &mut Material,
    table: &mut TextureTable<'_>,
) -> Result<(), String> {
    let owner = label("material", m, json.name.as_deref());
    for use_ in slots(json, &owner)? {
        let Some(texture) = table.get(&use_, m)? else { continue };
        let r = TextureRef { texture, tex_coord: use_.tex_coord, transform: use_.transform };
        match use_.slot {
            Slot::BaseColor => material.inputs.base_color = Some(r),
            Slot::Emissive => material.inputs.emissive = Some(r),
            Slot::Normal => material.inputs.normal = Some((r, use_.scale)),
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: DVec2, b: DVec2) -> bool {
        (a - b).abs().max_element() < 1e-12
    }

    #[test]
    fn the_transform_matches_the_extensions_worked_example() {
        // "offset [0, 1], rotation π/2, scale [0.5, 0.5]: only the lower left quadrant of the source
        // image, rotated clockwise 90°" — the uv square's corners land on that quadrant's.
        let m = transform_matrix(DVec2::new(0.0, 1.0), std::f64::consts::FRAC_PI_2, DVec2::splat(0.5));
        let at = |u: f64, v: f64| m.transform_point2(DVec2::new(u, v));
        assert!(close(at(0.0, 0.0), DVec2::new(0.0, 1.0)), "{}", at(0.0, 0.0));
        assert!(close(at(1.0, 0.0), DVec2::new(0.0, 0.5)), "{}", at(1.0, 0.0));
        assert!(close(at(0.0, 1.0), DVec2::new(0.5, 1.0)), "{}", at(0.0, 1.0));
        assert!(close(at(1.0, 1.0), DVec2::new(0.5, 0.5)), "{}", at(1.0, 1.0));
        // The second example: offset [0, 1], scale [1, -1] flips v.
        let m = transform_matrix(DVec2::new(0.0, 1.0), 0.0, DVec2::new(1.0, -1.0));
        assert!(close(m.transform_point2(DVec2::new(0.25, 0.125)), DVec2::new(0.25, 0.875)));
    }

    #[test]
    fn the_transform_is_translation_rotation_scale_in_that_order() {
        // By hand: S then R then T, θ = 30°: (1, 0) → (2, 0) → (2 cos θ, −2 sin θ) → + (0.5, 0.25).
        let t = 30f64.to_radians();
        let m = transform_matrix(DVec2::new(0.5, 0.25), t, DVec2::new(2.0, 3.0));
        let p = m.transform_point2(DVec2::X);
        assert!(close(p, DVec2::new(0.5 + 2.0 * t.cos(), 0.25 - 2.0 * t.sin())), "{p}");
        let p = m.transform_point2(DVec2::Y);
        assert!(close(p, DVec2::new(0.5 + 3.0 * t.sin(), 0.25 + 3.0 * t.cos())), "{p}");
        assert_eq!(transform_matrix(DVec2::ZERO, 0.0, DVec2::ONE), DMat3::IDENTITY);
    }

    #[test]
    fn transform_json_defaults_and_errors() {
        let (m, set) = texture_transform(&serde_json::json!({}), "x").unwrap();
        assert_eq!((m, set), (DMat3::IDENTITY, None));
        let (_, set) = texture_transform(&serde_json::json!({"texCoord": 1}), "x").unwrap();
        assert_eq!(set, Some(1));
        for bad in [serde_json::json!({"offset": [1]}), serde_json::json!({"rotation": "r"}), serde_json::json!({"texCoord": -1})]
        {
            let err = texture_transform(&bad, "material 0: baseColorTexture KHR_texture_transform").unwrap_err();
            assert!(err.starts_with("material 0: baseColorTexture KHR_texture_transform: ") && !err.contains('\n'), "{err}");
        }
    }
}
