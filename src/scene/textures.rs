//! Textures as materials refer to them: where each one's image comes from, decoding it to RGBA8,
//! its sampler, and what the loader says about a texture whose image it cannot use (its only
//! source in an extension such as KHR_texture_basisu, none, a missing file, an undecodable image).

use super::accessors::view_bytes;
use super::conventions::label;
use super::extensions::TEXTURE_SOURCES;
use super::files::{decode_data_uri, read_capped, Buffers, ImagePolicy};
use super::images::{self, DecodeLimits};
use super::printable;
use super::surface::{Filter, Sampler, Wrap};
use gltf::json::validation::Checked;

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

/// Image `i`'s source, or why the file leaves it without one, as the end of a sentence naming the
/// texture. The gltf crate's `Image::source` unwraps a buffer view image's mimeType and a missing
/// uri, and so panics on such an image: those are checked on the JSON first (references in range
/// are the schema check's).
pub(crate) fn image_source<'a>(document: &'a gltf::Document, i: usize) -> Result<gltf::image::Source<'a>, String> {
    let json = document.as_json().images.get(i).ok_or_else(|| format!("its image {i} does not exist"))?;
    match (&json.buffer_view, &json.uri) {
        (Some(view), _) if json.mime_type.is_none() => {
            return Err(format!("its image {i} is in buffer view {} and has no mimeType", view.value()))
        }
        (None, None) => return Err(format!("its image {i} has neither a uri nor a bufferView")),
        _ => {}
    }
    document.images().nth(i).map(|image| image.source()).ok_or_else(|| format!("its image {i} does not exist"))
}

/// Whether a texture's image is there to read (without decoding it: for `illume inspect`).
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
        TextureSource::Image(i) => match image_source(document, i) {
            Ok(gltf::image::Source::Uri { uri, .. }) if !uri.starts_with("data:") => match buffers.image_file(uri) {
                Ok(_) => Availability::Present,
                Err(e) => Availability::Unusable(format!("its image {i}: {e}")),
            },
            Ok(_) => Availability::Present,
            Err(why) => Availability::Unusable(why),
        },
        TextureSource::Extension { extension, format, .. } => {
            Availability::Unusable(format!("its image is {format} ({extension}), which illume does not decode"))
        }
        TextureSource::None => Availability::Unusable("has no image".into()),
    }
}

/// Why texture `t` has no image to decode (an extension's format, none at all), or its image index.
pub(crate) fn image_of(document: &gltf::Document, t: usize) -> Result<usize, Unusable> {
    match source(document, t) {
        TextureSource::Image(i) => Ok(i),
        TextureSource::Extension { extension, format, .. } => {
            Err(Unusable::Fallback(format!("its image is {format} ({extension}), which illume does not decode")))
        }
        TextureSource::None => Err(Unusable::Missing("has no image".into())),
    }
}

/// Image `i`'s bytes, read from its buffer view, data URI or file (under the path policy and the
/// size cap), if they are PNG or JPEG (the image formats glTF 2.0 allows without an extension).
/// The error is the end of a sentence naming a texture that reads the image.
pub(crate) fn image_bytes<'b>(
    document: &'b gltf::Document,
    buffers: &'b Buffers,
    i: usize,
) -> Result<std::borrow::Cow<'b, [u8]>, Unusable> {
    let bytes: std::borrow::Cow<'_, [u8]> = match image_source(document, i).map_err(Unusable::Missing)? {
        gltf::image::Source::View { view, .. } => {
            let what = format!("image {i}");
            view_bytes(&view, buffers, &what).map_err(|e| Unusable::Missing(format!("its image {i}: {e}")))?.into()
        }
        gltf::image::Source::Uri { uri, .. } if uri.starts_with("data:") => {
            decode_data_uri(uri).map_err(|e| Unusable::Missing(format!("its image {i}: bad data URI: {e}")))?.into()
        }
        gltf::image::Source::Uri { uri, .. } => {
            let path = buffers.image_file(uri).map_err(|e| Unusable::Missing(format!("its image {i}: {e}")))?;
            read_capped(&path, buffers.limit)
                .map_err(|e| Unusable::Missing(format!("its image {i} '{}': {e}", printable(uri))))?
                .into()
        }
    };
    match image::guess_format(&bytes) {
        Ok(image::ImageFormat::Png | image::ImageFormat::Jpeg) => Ok(bytes),
        Ok(other) => {
            let name = other.extensions_str().first().copied().unwrap_or("?").to_uppercase();
            Err(Unusable::Fallback(format!("its image {i} is {name}, which illume does not decode (PNG and JPEG it does)")))
        }
        Err(_) => Err(Unusable::Fallback(format!("its image {i} is not PNG or JPEG"))),
    }
}

/// How the loader names image `i`: "image 3 'wood.png'" (its name, else its file's URI).
pub(crate) fn image_label(document: &gltf::Document, i: usize) -> String {
    let json = document.as_json().images.get(i);
    let uri = json.and_then(|j| j.uri.as_deref()).filter(|u| !u.starts_with("data:"));
    label("image", i, json.and_then(|j| j.name.as_deref()).or(uri))
}

/// Image `i` decoded to RGBA8 (rows from the top) within `limits`, from [`image_bytes`]. The
/// decoder's own image is converted in place where it is RGBA8 already, and dropped as soon as
/// the copy is made otherwise. The error is the end of a sentence naming a texture that reads the
/// image, and says whether the image is missing or not decodable.
pub(crate) fn decode(
    document: &gltf::Document,
    buffers: &Buffers,
    i: usize,
    limits: DecodeLimits,
) -> Result<super::materials::Decoded, Unusable> {
    let bytes = image_bytes(document, buffers, i)?;
    let decoded = images::decode(&bytes, limits).map_err(|e| Unusable::Fallback(format!("its image {i}: {e}")))?;
    drop(bytes);
    let rgba = decoded.into_rgba8();
    let (w, h) = rgba.dimensions();
    if w == 0 || h == 0 {
        return Err(Unusable::Fallback(format!("its image {i} has no pixels")));
    }
    Ok((w, h, rgba.into_raw()))
}

/// Why a texture's image is not used: the reason, as the end of a sentence naming the texture.
#[derive(Clone, Debug, PartialEq, Eq)]
pub(crate) enum Unusable {
    /// There is an image, but illume does not decode it (KTX2, WebP, a broken PNG, ...).
    Fallback(String),
    /// There is no image to read (none given, a file that is absent or refused).
    Missing(String),
}

impl Unusable {
    pub(crate) fn why(&self) -> &str {
        match self {
            Unusable::Fallback(why) | Unusable::Missing(why) => why,
        }
    }
}

/// Texture `t`'s glTF sampler as a [`Sampler`]: wrap per axis; a minification filter with
/// `_MIPMAP_` is the filter within a level plus the one between levels; a filter the file leaves
/// out (or no sampler at all) is [`Sampler::default`]'s.
pub(crate) fn sampler(document: &gltf::Document, t: usize) -> Sampler {
    use gltf::json::texture::{MagFilter, MinFilter, WrappingMode};
    let root = document.as_json();
    let default = Sampler::default();
    let Some(s) = root.textures.get(t).and_then(|t| t.sampler).and_then(|i| root.samplers.get(i.value())) else {
        return default;
    };
    let wrap = |w: &Checked<WrappingMode>| match w {
        Checked::Valid(WrappingMode::ClampToEdge) => Wrap::ClampToEdge,
        Checked::Valid(WrappingMode::MirroredRepeat) => Wrap::MirroredRepeat,
        _ => Wrap::Repeat,
    };
    let mag = match s.mag_filter {
        Some(Checked::Valid(MagFilter::Nearest)) => Filter::Nearest,
        Some(Checked::Valid(MagFilter::Linear)) => Filter::Linear,
        _ => default.mag,
    };
    let (min, mipmap) = match s.min_filter {
        Some(Checked::Valid(MinFilter::Nearest)) => (Filter::Nearest, None),
        Some(Checked::Valid(MinFilter::Linear)) => (Filter::Linear, None),
        Some(Checked::Valid(MinFilter::NearestMipmapNearest)) => (Filter::Nearest, Some(Filter::Nearest)),
        Some(Checked::Valid(MinFilter::LinearMipmapNearest)) => (Filter::Linear, Some(Filter::Nearest)),
        Some(Checked::Valid(MinFilter::NearestMipmapLinear)) => (Filter::Nearest, Some(Filter::Linear)),
        Some(Checked::Valid(MinFilter::LinearMipmapLinear)) => (Filter::Linear, Some(Filter::Linear)),
        _ => (default.min, default.mipmap),
    };
    Sampler { wrap_s: wrap(&s.wrap_s), wrap_t: wrap(&s.wrap_t), mag, min, mipmap }
}

/// How the loader names texture `t` in slot `slot` of material `m`: "texture 0 'T' (baseColorTexture
/// of material 0 'M')".
pub(crate) fn owner(document: &gltf::Document, t: usize, slot: &str, m: usize) -> String {
    let root = document.as_json();
    format!(
        "{} ({slot} of {})",
        label("texture", t, root.textures.get(t).and_then(|x| x.name.as_deref())),
        label("material", m, root.materials.get(m).and_then(|x| x.name.as_deref()))
    )
}

/// The warning (or under [`ImagePolicy::Strict`], the error) for a texture whose image is not used.
pub(crate) fn unusable(owner: &str, why: &str, policy: ImagePolicy) -> Result<String, String> {
    match policy {
        ImagePolicy::Strict => Err(format!("{owner}: {why} (allowed without --strict: the factors are used)")),
        ImagePolicy::Fallback => Ok(format!("{owner}: {why}: the material's factors are used")),
    }
}
