//! Loading a glTF 2.0 file (`.gltf` with embedded or external buffers, or `.glb`) into a flat,
//! validated [`Scene`].
//!
//! The `gltf` crate parses and validates the JSON (references, enums, required fields); everything
//! past that is done here, because `gltf::import` and its `Reader` trust the file: a GLB header with a
//! length below 12 underflows, a buffer URI with bad percent-encoding hits an `unwrap`, an accessor
//! larger than its buffer view panics on slicing, and even the schema validation indexes `accessors`
//! with an unchecked POSITION reference. So this module pre-checks that reference and the GLB header,
//! reads the buffers itself, and [`super::accessors`] checks every byte range before reading it.
//! Nothing from the file can panic (no `catch_unwind` needed; fuzzed with mutated JSON and GLB bytes);
//! every problem becomes one line naming the object at fault.

use super::conventions::{label, material_from_gltf, scene_lighting};
use super::meshes::{append_mesh, Target};
use super::{cameras, lights, validate, Material, Scene};
use crate::error::{Error, Result};
use glam::{DMat4, DQuat, DVec3};
use gltf::buffer::Source;
use gltf::json::mesh::Semantic;
use gltf::json::validation::{Checked, Validate};
use std::path::Path;

/// Loads and flattens the default scene of a glTF file (scene 0 when the file names no default).
pub fn load(path: &Path) -> Result<Scene> {
    load_inner(path).map_err(|message| Error::scene(path, message))
}

fn load_inner(path: &Path) -> Result<Scene, String> {
    let bytes = std::fs::read(path).map_err(|e| format!("cannot read file: {e}"))?;
    let gltf::Gltf { document, blob } = parse(&bytes)?;
    let major = document.as_json().asset.version.split('.').next().unwrap_or_default().to_owned();
    if major != "2" {
        return Err(format!("glTF version {} is not supported (only 2.x is)", document.as_json().asset.version));
    }
    let buffers = load_buffers(&document, path.parent().unwrap_or(Path::new(".")), blob)?;
    let gltf_scene = document.default_scene().or_else(|| document.scenes().next()).ok_or("the file defines no scene")?;

    let mut materials = document.materials().map(|m| material_from_gltf(&m)).collect::<Result<Vec<_>, _>>()?;
    let (ambient, background) = scene_lighting(&gltf_scene)?;
    let mut scene = Scene { ambient, background, ..Scene::default() };
    // Primitives without a material get glTF's default material, appended once after the file's own.
    let mut default_index = None;
    let mut material_index = |index: Option<usize>| match index {
        Some(i) => i as u32,
        None => *default_index.get_or_insert_with(|| {
            materials.push(Material::default());
            materials.len() as u32 - 1
        }),
    };
    let mut target = Target {
        vertices: &mut scene.vertices,
        indices: &mut scene.indices,
        meshes: &mut scene.meshes,
        material_index: &mut material_index,
    };
    flatten(&document, &gltf_scene, &buffers, &mut target, &mut scene.lights, &mut scene.cameras)?;
    if materials.is_empty() {
        materials.push(Material::default());
    }
    scene.materials = materials;
    validate::validate(&scene)?;
    Ok(scene)
}

/// Parses JSON or GLB and runs `gltf`'s validation, telling apart "not glTF at all", broken JSON,
/// a broken GLB container and a well-formed file that breaks the glTF schema.
fn parse(bytes: &[u8]) -> Result<gltf::Gltf, String> {
    let is_glb = bytes.starts_with(b"glTF");
    if is_glb {
        // gltf 1.4 computes `header.length - 12` unchecked: reject such headers before it does.
        let length = bytes.get(8..12).map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]));
        if length.is_none_or(|n| n < 20) {
            return Err("malformed GLB: header is truncated or declares a length below 20 bytes".into());
        }
    } else {
        let text = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes);
        if text.iter().find(|b| !b.is_ascii_whitespace()) != Some(&b'{') {
            return Err("not a glTF file (neither a JSON object nor binary glTF)".into());
        }
    }
    let gltf = gltf::Gltf::from_slice_without_validation(bytes).map_err(|e| match e {
        gltf::Error::Deserialize(e) if is_glb => format!("malformed JSON in GLB: {e}"),
        gltf::Error::Deserialize(e) => format!("malformed JSON: {e}"),
        e if is_glb => format!("malformed GLB: {e}"),
        e => format!("cannot parse glTF: {e}"),
    })?;
    // gltf's own schema checks (references in range, required fields, known enums), run here rather
    // than by `Gltf::from_slice` so that one rule can be relaxed: POSITION `min`/`max` are required by
    // the spec but unused here (bounds come from the data), and many exporters omit them.
    let root = gltf.document.as_json();
    // gltf-json's POSITION min/max check indexes `accessors` with the POSITION reference before that
    // reference is checked, and panics when it is out of range: check those references first.
    for (m, mesh) in root.meshes.iter().enumerate() {
        for (p, primitive) in mesh.primitives.iter().enumerate() {
            let position = primitive.attributes.get(&Checked::Valid(Semantic::Positions));
            if position.is_some_and(|i| i.value() >= root.accessors.len()) {
                return Err(format!("invalid glTF: meshes[{m}].primitives[{p}].attributes[\"POSITION\"]: Index out of range"));
            }
        }
    }
    let mut problems = Vec::new();
    root.validate(root, gltf::json::Path::new, &mut |path: &dyn Fn() -> gltf::json::Path, error| {
        let path = path();
        if !(path.as_str().ends_with(".min") || path.as_str().ends_with(".max")) {
            problems.push(format!("{path}: {error}"));
        }
    });
    match problems.len() {
        0 => Ok(gltf),
        1 => Err(format!("invalid glTF: {}", problems[0])),
        n => Err(format!("invalid glTF: {} (and {} more problems)", problems[0], n - 1)),
    }
}

/// Reads every buffer: the GLB binary chunk, a base64 `data:` URI, or a file relative to the glTF.
fn load_buffers(document: &gltf::Document, base: &Path, mut blob: Option<Vec<u8>>) -> Result<Vec<Vec<u8>>, String> {
    let mut out = Vec::new();
    for buffer in document.buffers() {
        let owner = label("buffer", buffer.index(), buffer.name());
        let data = match buffer.source() {
            Source::Bin => blob.take().ok_or_else(|| format!("{owner} refers to the GLB binary chunk, which is missing"))?,
            Source::Uri(uri) if uri.starts_with("data:") => {
                gltf::buffer::Data::from_source(Source::Uri(uri), None).map_err(|e| format!("{owner}: bad data URI: {e}"))?.0
            }
            Source::Uri(uri) => {
                let relative =
                    percent_decode(uri).ok_or_else(|| format!("{owner}: URI '{uri}' is not valid percent-encoded UTF-8"))?;
                let file = match relative.strip_prefix("file://").or(relative.strip_prefix("file:")) {
                    Some(absolute) => absolute.into(),
                    None if relative.contains(':') => return Err(format!("{owner}: URI '{uri}' has an unsupported scheme")),
                    None => base.join(&relative),
                };
                std::fs::read(&file).map_err(|e| format!("{owner}: cannot read external buffer '{}': {e}", file.display()))?
            }
        };
        if data.len() < buffer.length() {
            return Err(format!("{owner} holds {} bytes but declares byteLength {}", data.len(), buffer.length()));
        }
        out.push(data);
    }
    Ok(out)
}

/// RFC 3986 percent-decoding; None if an escape is malformed or the result is not UTF-8.
fn percent_decode(uri: &str) -> Option<String> {
    let bytes = uri.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' {
            let hex = std::str::from_utf8(bytes.get(i + 1..i + 3)?).ok()?;
            out.push(u8::from_str_radix(hex, 16).ok()?);
            i += 3;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    String::from_utf8(out).ok()
}

/// Walks the scene's node trees depth-first (parents before children, children in file order),
/// composing world = parent × local in f64, and collects meshes, lights and cameras in that order.
/// An explicit stack (not recursion) so a deep hierarchy cannot overflow the thread's stack.
fn flatten(
    document: &gltf::Document,
    scene: &gltf::Scene<'_>,
    buffers: &[Vec<u8>],
    target: &mut Target<'_>,
    lights_out: &mut Vec<super::Light>,
    cameras_out: &mut Vec<super::Camera>,
) -> Result<(), String> {
    let mut visited = vec![false; document.nodes().len()];
    let mut stack: Vec<(gltf::Node<'_>, DMat4)> = scene.nodes().map(|n| (n, DMat4::IDENTITY)).collect();
    stack.reverse(); // popped from the end: the first root comes first
    while let Some((node, parent)) = stack.pop() {
        let owner = label("node", node.index(), node.name());
        // glTF requires node hierarchies to be disjoint trees; a cycle would otherwise loop forever.
        if std::mem::replace(&mut visited[node.index()], true) {
            return Err(format!("{owner} is reached twice: node hierarchies must be trees"));
        }
        let world =
            parent * local_matrix(&node.transform()).ok_or_else(|| format!("{owner}: rotation quaternion has zero length"))?;
        if !world.is_finite() {
            return Err(format!("{owner}: world transform is not finite"));
        }
        if let Some(mesh) = node.mesh() {
            append_mesh(&mesh, &world, buffers, target)?;
        }
        if let Some(light) = node.light() {
            lights_out.push(lights::convert(&light, &node, &world)?);
        }
        if let Some(camera) = node.camera() {
            cameras_out.push(cameras::convert(&camera, &node, &world)?);
        }
        let children: Vec<_> = node.children().collect();
        stack.extend(children.into_iter().rev().map(|child| (child, world)));
    }
    Ok(())
}

/// The node's local matrix in f64: the given matrix, or T × R × S. The quaternion is normalised
/// (writers round it to f32); None if it is zero.
fn local_matrix(transform: &gltf::scene::Transform) -> Option<DMat4> {
    match *transform {
        gltf::scene::Transform::Matrix { matrix } => Some(DMat4::from_cols_array_2d(&matrix.map(|c| c.map(f64::from)))),
        gltf::scene::Transform::Decomposed { translation, rotation, scale } => {
            let [x, y, z, w] = rotation.map(f64::from);
            let q = DQuat::from_xyzw(x, y, z, w);
            let len = q.length();
            if !(len.is_finite() && len > 0.0) {
                return None;
            }
            let t = DVec3::from(translation.map(f64::from));
            let s = DVec3::from(scale.map(f64::from));
            Some(DMat4::from_scale_rotation_translation(s, q / len, t))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percent_decoding() {
        assert_eq!(percent_decode("a%20b.bin").as_deref(), Some("a b.bin"));
        assert_eq!(percent_decode("plain.bin").as_deref(), Some("plain.bin"));
        assert_eq!(percent_decode("bad%2"), None);
        assert_eq!(percent_decode("bad%zz"), None);
        assert_eq!(percent_decode("%FF"), None, "not UTF-8");
    }

    #[test]
    fn parse_tells_the_failures_apart() {
        let err = |b: &[u8]| parse(b).err().unwrap_or_default();
        assert!(err(b"\x00\x01garbage").starts_with("not a glTF file"));
        assert!(err(b"{\"asset\": ").starts_with("malformed JSON"));
        assert!(err(b"glTF\x02\x00\x00\x00\x04\x00\x00\x00").starts_with("malformed GLB"));
        assert!(err(b"glTF").starts_with("malformed GLB"));
        let invalid = err(br#"{"asset":{"version":"2.0"},"scenes":[{"nodes":[5]}]}"#);
        assert!(invalid.starts_with("invalid glTF: scenes[0].nodes[0]"), "{invalid}");
        assert!(parse(br#" {"asset":{"version":"2.0"}}"#).is_ok());
    }
}
