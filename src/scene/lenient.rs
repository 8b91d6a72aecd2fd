//! Where glTF-Validator accepts a file that the `gltf` crate's strict reading refuses: the JSON
//! repairs made before a second attempt at deserialising, and the schema problems tolerated after it.
//!
//! The repairs (only when the strict deserialisation fails, so a file that reads as it is is read as
//! it is):
//! - an integer written as a float with no fraction (`1.0`, `1e0`): JSON has one number type, and
//!   glTF-Validator reads such values as integers; the `gltf` crate wants an integer;
//! - a scene without `nodes` (optional in glTF 2.0) gets an empty list;
//! - an animation channel whose target names no node (the spec lets an extension such as
//!   KHR_animation_pointer supply the target) is dropped: illume can only animate nodes.
//!
//! The tolerated problems (each is handled where the data is used):
//! - an accessor without `bufferView` (it reads as zeros, then its sparse values);
//! - a texture without `source` (its image may be in an extension; the material's factors are used);
//! - a primitive without POSITION (optional since glTF 2.0.1; the primitive is not drawn, with a warning);
//! - POSITION `min`/`max`, required but unused (bounds come from the data);
//! - a light, camera, image MIME type or animation path that is not one of the known values
//!   (glTF-Validator warns, VALUE_NOT_IN_LIST): an unknown light or camera type is skipped with a
//!   warning, the others are not used;
//! - an accessor of unknown type or component type that nothing refers to;
//! - `extensionsRequired`: checked against illume's own list instead ([`super::extensions`]).

use gltf::json::validation::Error;
use serde_json::Value;

/// The largest integer an f64 holds exactly (2^53).
const EXACT: f64 = 9_007_199_254_740_992.0;

/// Applies the repairs to `value` (a glTF document); returns what was repaired, one line each.
pub(crate) fn repair(value: &mut Value) -> Vec<String> {
    let mut notes = Vec::new();
    let mut floats = 0;
    integers(value, &mut floats);
    if floats > 0 {
        notes.push(format!("{floats} integral numbers written as floats (1.0) read as integers"));
    }
    if let Some(scenes) = value.get_mut("scenes").and_then(Value::as_array_mut) {
        for (i, scene) in scenes.iter_mut().enumerate() {
            if let Some(scene) = scene.as_object_mut().filter(|s| !s.contains_key("nodes")) {
                scene.insert("nodes".into(), Value::Array(Vec::new()));
                notes.push(format!("scene {i} has no nodes"));
            }
        }
    }
    if let Some(animations) = value.get_mut("animations").and_then(Value::as_array_mut) {
        for (a, animation) in animations.iter_mut().enumerate() {
            let Some(channels) = animation.get_mut("channels").and_then(Value::as_array_mut) else { continue };
            let before = channels.len();
            channels.retain(|c| c.get("target").is_none_or(|t| !t.is_object() || t.get("node").is_some()));
            if channels.len() < before {
                notes.push(format!("animation {a}: {} channels target no node (not animated)", before - channels.len()));
            }
        }
    }
    notes
}

/// Turns every float with no fraction (within ±2^53) into an integer, outside `extras`.
fn integers(value: &mut Value, count: &mut usize) {
    match value {
        Value::Number(n) if n.is_f64() => {
            let x = n.as_f64().unwrap_or(f64::NAN);
            if x.fract() == 0.0 && x.abs() <= EXACT {
                *value = if x >= 0.0 { Value::from(x as u64) } else { Value::from(x as i64) };
                *count += 1;
            }
        }
        Value::Array(items) => items.iter_mut().for_each(|v| integers(v, count)),
        Value::Object(map) => map.iter_mut().filter(|(k, _)| *k != "extras").for_each(|(_, v)| integers(v, count)),
        _ => {}
    }
}

/// `path` with every `[index]` emptied: "accessors[3].bufferView" → "accessors[].bufferView".
fn shape(path: &str) -> String {
    let mut out = String::with_capacity(path.len());
    let mut in_index = false;
    for c in path.chars() {
        match c {
            '[' => {
                in_index = true;
                out.push('[');
            }
            ']' => {
                in_index = false;
                out.push(']');
            }
            _ if in_index && c.is_ascii_digit() => {}
            _ => out.push(c),
        }
    }
    out
}

/// Whether a problem the `gltf` crate's schema check reports at `path` is one glTF-Validator
/// accepts and illume handles where the data is used. `referenced` says whether accessor `i` is
/// referred to (by a mesh, animation or skin): an unknown type is only tolerated on one that is not.
/// `root` is the document (a camera of unknown type needs neither `perspective` nor `orthographic`).
pub(crate) fn tolerated(path: &str, error: Error, root: &gltf::json::Root, referenced: impl Fn(usize) -> bool) -> bool {
    let s = shape(path);
    if s == "cameras[]" && error == Error::Missing {
        let camera = root.cameras.get(first_index(path));
        return camera.is_some_and(|c| matches!(c.type_, gltf::json::validation::Checked::Invalid));
    }
    // POSITION min/max: required by the spec, unused here.
    if error == Error::Missing && (path.ends_with(".min") || path.ends_with(".max")) {
        return true;
    }
    match (s.as_str(), error) {
        ("accessors[].bufferView" | "textures[].source" | "meshes[].primitives[].attributes[\"POSITION\"]", Error::Missing) => {
            true
        }
        ("accessors[].type" | "accessors[].componentType", Error::Invalid) => !referenced(first_index(path)),
        (
            "extensions.khrLightsPunctual.lights[].type"
            | "cameras[].type"
            | "images[].mimeType"
            | "animations[].channels[].target.path"
            | "animations[].samplers[].interpolation",
            Error::Invalid,
        ) => true,
        _ => s.starts_with("extensionsRequired[]") && error == Error::Unsupported,
    }
}

/// The first `[index]` in `path`.
fn first_index(path: &str) -> usize {
    path.split('[').nth(1).and_then(|r| r.split(']').next()).and_then(|i| i.parse().ok()).unwrap_or(usize::MAX)
}

/// Which accessors the document refers to: mesh attributes, indices and morph targets, animation
/// samplers, skins' inverse bind matrices.
pub(crate) fn referenced_accessors(root: &gltf::json::Root) -> Vec<bool> {
    let mut used = vec![false; root.accessors.len()];
    let mut mark = |i: usize| {
        if let Some(u) = used.get_mut(i) {
            *u = true;
        }
    };
    for mesh in &root.meshes {
        for p in &mesh.primitives {
            p.attributes.values().for_each(|a| mark(a.value()));
            p.indices.iter().for_each(|a| mark(a.value()));
            for target in p.targets.iter().flatten() {
                target.positions.iter().chain(&target.normals).chain(&target.tangents).for_each(|a| mark(a.value()));
            }
        }
    }
    for animation in &root.animations {
        for s in &animation.samplers {
            mark(s.input.value());
            mark(s.output.value());
        }
    }
    for skin in &root.skins {
        skin.inverse_bind_matrices.iter().for_each(|a| mark(a.value()));
    }
    used
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn integral_floats_become_integers_outside_extras() {
        let mut v = json!({"a": 1.0, "b": [2e0, 0.5, -3.0, 1e300], "extras": {"k": 4.0}, "c": {"extras": 5.0, "d": 6.0}});
        let notes = repair(&mut v);
        assert_eq!(v, json!({"a": 1, "b": [2, 0.5, -3, 1e300], "extras": {"k": 4.0}, "c": {"extras": 5.0, "d": 6}}));
        assert!(v["a"].is_u64() && v["b"][2].is_i64() && v["extras"]["k"].is_f64());
        assert_eq!(notes.len(), 1, "{notes:?}");
    }

    #[test]
    fn scenes_get_nodes_and_nodeless_channels_go() {
        let mut v = json!({
            "scenes": [{"name": "s"}, {"nodes": [0]}],
            "animations": [{"channels": [{"sampler": 0, "target": {"path": "pointer"}}, {"sampler": 0, "target": {"node": 0, "path": "rotation"}}]}]
        });
        let notes = repair(&mut v);
        assert_eq!(v["scenes"], json!([{"name": "s", "nodes": []}, {"nodes": [0]}]));
        assert_eq!(v["animations"][0]["channels"].as_array().map(Vec::len), Some(1));
        assert_eq!(notes.len(), 2, "{notes:?}");
    }

    #[test]
    fn what_is_tolerated() {
        let none = |_: usize| false;
        let json = json!({"asset": {"version": "2.0"}, "cameras": [{"type": "fisheye"}, {"type": "perspective"}]});
        let root = gltf::json::Root::from_slice(&serde_json::to_vec(&json).unwrap()).unwrap();
        assert!(tolerated("cameras[0]", Error::Missing, &root, none), "unknown type: no projection object needed");
        assert!(!tolerated("cameras[1]", Error::Missing, &root, none), "perspective without its object");
        assert!(tolerated("accessors[12].bufferView", Error::Missing, &root, none));
        assert!(!tolerated("accessors[12].bufferView", Error::IndexOutOfBounds, &root, none));
        assert!(tolerated("textures[0].source", Error::Missing, &root, none));
        assert!(tolerated("meshes[1].primitives[0].attributes[\"POSITION\"]", Error::Missing, &root, none));
        assert!(!tolerated("meshes[1].primitives[0].attributes[\"POSITION\"]", Error::IndexOutOfBounds, &root, none));
        assert!(!tolerated("textures[0].source", Error::IndexOutOfBounds, &root, none));
        assert!(tolerated("accessors[3].type", Error::Invalid, &root, none));
        assert!(!tolerated("accessors[3].type", Error::Invalid, &root, |i| i == 3));
        assert!(tolerated("extensions.khrLightsPunctual.lights[0].type", Error::Invalid, &root, none));
        assert!(!tolerated("extensions.khrLightsPunctual.lights[0].spot", Error::Missing, &root, none));
        assert!(tolerated("extensionsRequired[0] = \"KHR_materials_unlit\"", Error::Unsupported, &root, none));
        assert!(!tolerated("meshes[0].primitives[0].mode", Error::Invalid, &root, none));
        assert!(!tolerated("scenes[0].nodes[0]", Error::IndexOutOfBounds, &root, none));
    }
}
