//! Textures as materials refer to them, and where each one's image comes from. illume shades with
//! the materials' factors only; the loader says so once, and names each texture whose image it
//! could not have used anyway (its only source in an extension such as KHR_texture_basisu, or none).

use super::conventions::label;
use super::extensions::TEXTURE_SOURCES;
use super::files::{Buffers, ImagePolicy};

/// The texture slots of a glTF material: (slot name, texture index).
pub(crate) fn material_slots(m: &gltf::json::Material) -> Vec<(&'static str, usize)> {
    let pbr = &m.pbr_metallic_roughness;
    [
        ("baseColorTexture", pbr.base_color_texture.as_ref().map(|t| t.index.value())),
        ("metallicRoughnessTexture", pbr.metallic_roughness_texture.as_ref().map(|t| t.index.value())),
        ("normalTexture", m.normal_texture.as_ref().map(|t| t.index.value())),
        ("occlusionTexture", m.occlusion_texture.as_ref().map(|t| t.index.value())),
        ("emissiveTexture", m.emissive_texture.as_ref().map(|t| t.index.value())),
    ]
    .into_iter()
    .filter_map(|(slot, t)| Some((slot, t?)))
    .collect()
}

/// Where a texture's image comes from.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum TextureSource {
    /// `source`: image `image` (an extension may offer another, preferred, image as well).
    Image(usize),
    /// Only an extension gives the image: (extension, its image format, the image index if given).
    Extension { extension: &'static str, format: &'static str, image: Option<usize> },
    /// No image at all.
    None,
}

/// Texture `t`'s image source.
pub fn source(document: &gltf::Document, t: usize) -> TextureSource {
    let Some(texture) = document.textures().nth(t) else { return TextureSource::None };
    if let Some(image) = texture.source() {
        return TextureSource::Image(image.index());
    }
    let others = texture.extensions();
    for (extension, format) in TEXTURE_SOURCES {
        if let Some(ext) = others.and_then(|o| o.get(*extension)) {
            let image = ext.get("source").and_then(serde_json::Value::as_u64).map(|i| i as usize);
            return TextureSource::Extension { extension, format, image };
        }
    }
    TextureSource::None
}

/// Whether illume could read a texture's image (it does not apply textures yet: see [`warnings`]).
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Availability {
    /// The image is embedded (buffer view, data URI) or its file exists under the path policy.
    Present,
    /// Not usable: why, as the end of a sentence naming the texture ("its image is KTX2 ...").
    Unusable(String),
}

/// Texture `t`'s [`Availability`]: its source, and for an external image, whether the file is there.
pub(crate) fn availability(document: &gltf::Document, buffers: &Buffers, t: usize) -> Availability {
    match source(document, t) {
        TextureSource::Image(i) => match document.images().nth(i).map(|image| image.source()) {
            Some(gltf::image::Source::Uri { uri, .. }) if !uri.starts_with("data:") => match buffers.image_file(uri) {
                Ok(_) => Availability::Present,
                Err(e) => Availability::Unusable(format!("its image {i}: {e}")),
            },
            _ => Availability::Present,
        },
        TextureSource::Extension { extension, format, .. } => {
            Availability::Unusable(format!("its image is {format} ({extension}), which illume does not decode"))
        }
        TextureSource::None => Availability::Unusable("has no image".into()),
    }
}

/// The loader's lines about textures, for the materials `drawn` marks (those the scene's primitives
/// use): each texture whose image is unusable (only in an extension, absent, or a file that cannot
/// be read), then one line saying that the factors are used. Under [`ImagePolicy::Strict`] the first
/// unusable texture is an error instead.
pub(crate) fn warnings(
    document: &gltf::Document,
    buffers: &Buffers,
    drawn: &[bool],
    policy: ImagePolicy,
) -> Result<Vec<String>, String> {
    let root = document.as_json();
    let mut named = vec![false; root.textures.len()];
    let mut out = Vec::new();
    let mut textured = 0;
    for (m, material) in root.materials.iter().enumerate().filter(|(m, _)| drawn.get(*m).copied().unwrap_or(false)) {
        let slots = material_slots(material);
        textured += usize::from(!slots.is_empty());
        for (slot, t) in slots {
            if named.get(t).is_none_or(|&n| n) {
                continue;
            }
            named[t] = true;
            if let Availability::Unusable(why) = availability(document, buffers, t) {
                let owner = format!(
                    "{} ({slot} of {})",
                    label("texture", t, root.textures[t].name.as_deref()),
                    label("material", m, material.name.as_deref())
                );
                match policy {
                    ImagePolicy::Strict => {
                        return Err(format!("{owner}: {why} (allowed without --strict: the factors are used)"))
                    }
                    ImagePolicy::Fallback => out.push(format!("{owner}: {why}: the material's factors are used")),
                }
            }
        }
    }
    if textured > 0 {
        out.push(format!(
            "textures are not applied: {textured} textured material{} shaded with {} factors (baseColorFactor, ...)",
            if textured == 1 { " is" } else { "s are" },
            if textured == 1 { "its" } else { "their" }
        ));
    }
    Ok(out)
}
