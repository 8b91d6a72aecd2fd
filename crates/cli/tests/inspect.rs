//! `illume inspect` (text and `--json`) and what `render` says about textures it cannot use, with
//! and without `--strict`.

use std::path::Path;
use std::process::Command;

/// (exit status, stdout, stderr).
fn illume(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_illume")).args(args).output().expect("run the illume binary");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn default_scene() -> String {
    concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/default.gltf").to_owned()
}

#[test]
fn inspect_reports_the_default_scene_as_text_and_json() {
    let (code, out, err) = illume(&["inspect", &default_scene()]);
    assert_eq!(code, 0, "{err}");
    assert!(err.is_empty(), "{err}");
    for line in [
        "render: loads, 12724 triangles",
        "mesh 0 'Sphere': 1 primitive, 2208 triangles, drawn 1 time",
        "light 0 'Sun': directional",
        "camera 0 'Main': perspective",
        "ignored: none",
    ] {
        assert!(out.contains(line), "{line:?} not in:\n{out}");
    }
    let (code, out, err) = illume(&["inspect", "--json", &default_scene()]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).expect("JSON");
    assert_eq!(v["render"]["triangles"], 12724);
    assert_eq!(v["lights"].as_array().map(Vec::len), Some(4));
    assert_eq!(v["lighting"], "scene");
}

/// A one-triangle file whose material's base colour texture is KTX2 only (KHR_texture_basisu).
fn ktx2_scene(dir: &Path) -> String {
    let bin: Vec<u8> =
        [[0f32, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]].iter().flatten().flat_map(|x| x.to_le_bytes()).collect();
    let uri = format!("data:application/octet-stream;base64,{}", base64(&bin));
    let json = serde_json::json!({
        "asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0, 1]}],
        "nodes": [{"mesh": 0}, {"extensions": {"KHR_lights_punctual": {"light": 0}}, "translation": [0, 0, 3]}],
        "extensionsUsed": ["KHR_lights_punctual", "KHR_texture_basisu"],
        "extensions": {"KHR_lights_punctual": {"lights": [{"type": "point", "intensity": 10}]}},
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "material": 0}]}],
        "materials": [{"name": "Wood", "pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}],
        "textures": [{"name": "Grain", "extensions": {"KHR_texture_basisu": {"source": 0}}}],
        "images": [{"uri": "grain.ktx2"}],
        "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 0]}],
        "bufferViews": [{"buffer": 0, "byteLength": 36}],
        "buffers": [{"byteLength": 36, "uri": uri}]
    });
    let path = dir.join("ktx2.gltf");
    std::fs::write(&path, serde_json::to_vec(&json).unwrap()).unwrap();
    path.to_str().unwrap().to_owned()
}

fn base64(bytes: &[u8]) -> String {
    const A: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    bytes
        .chunks(3)
        .flat_map(|c| {
            let n = (u32::from(c[0]) << 16) | (u32::from(*c.get(1).unwrap_or(&0)) << 8) | u32::from(*c.get(2).unwrap_or(&0));
            (0..4).map(move |i| if i <= c.len() { A[(n >> (18 - 6 * i) & 63) as usize] as char } else { '=' })
        })
        .collect()
}

#[test]
fn a_ktx2_texture_is_a_warning_then_factors_or_with_strict_an_error() {
    let dir = tempfile::tempdir().unwrap();
    let scene = ktx2_scene(dir.path());
    let (code, out, err) = illume(&["inspect", &scene]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("texture 0 'Grain': fallback, its image is KTX2 (KHR_texture_basisu)"), "{out}");
    assert!(out.contains("KHR_texture_basisu: the image is not decoded"), "{out}");

    let png = dir.path().join("out.png");
    let png_s = png.to_str().unwrap();
    let (code, _, err) = illume(&["render", &scene, "-o", png_s, "--width", "32", "--height", "24"]);
    assert_eq!(code, 0, "{err}");
    assert!(png.exists());
    let named: Vec<&str> = err.lines().filter(|l| l.contains("texture 0 'Grain'")).collect();
    assert_eq!(named.len(), 1, "one warning naming the texture:\n{err}");
    assert!(named[0].starts_with("illume: warning: ") && named[0].contains("factors are used"), "{}", named[0]);
    std::fs::remove_file(&png).unwrap();

    let (code, _, err) = illume(&["render", &scene, "-o", png_s, "--width", "32", "--height", "24", "--strict"]);
    assert_ne!(code, 0);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.contains("texture 0 'Grain'") && err.contains("KTX2") && err.contains("--strict"), "{err}");
    assert!(!png.exists(), "no image after an error");
}

#[test]
fn inspect_of_what_is_not_gltf_is_one_line() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("x.gltf");
    std::fs::write(&path, b"hello").unwrap();
    let (code, out, err) = illume(&["inspect", path.to_str().unwrap()]);
    assert_ne!(code, 0);
    assert!(out.is_empty());
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.contains("not a glTF file"), "{err}");
}
