//! The lighting, exposure and camera flags at the command line: the default rig and its one-line
//! notice, `--lights`, `--ambient`, `--light`, `--exposure` on the written file, `--look-at` as the
//! long camera flags. (Their bad values are in cli_errors.rs; the engine's side in
//! tests/scene_overrides.rs.)

#[path = "../../../tests/common/gltf_writer.rs"]
mod gltf_writer;

use gltf_writer::{Container, GltfWriter};
use serde_json::json;
use std::path::{Path, PathBuf};
use std::process::Command;

/// Runs `illume render <scene> -o <out> --width 64 --height 48 <extra>`: (exit code, stderr lines,
/// the image's linear RGB values if it was written).
fn render(scene: &Path, out: &Path, extra: &[&str]) -> (i32, Vec<String>, Option<Vec<f32>>) {
    let mut args = vec!["render", scene.to_str().unwrap(), "-o", out.to_str().unwrap(), "--width", "64", "--height", "48"];
    args.extend(extra);
    // With validation: a run that draws a validation message fails.
    let o = Command::new(env!("CARGO_BIN_EXE_illume"))
        .args(&args)
        .env("ILLUME_VALIDATION", "1")
        .output()
        .expect("run the illume binary");
    let lines = String::from_utf8_lossy(&o.stderr).lines().filter(|l| !l.trim().is_empty()).map(String::from).collect();
    let image = o.status.success().then(|| image::open(out).expect("read the image").into_rgb32f().into_raw());
    (o.status.code().unwrap_or(-1), lines, image)
}

/// A quad over [-1, 1]² at z = 0 facing +Z, the glTF default material, no lights, no camera.
fn lightless(dir: &Path) -> PathBuf {
    let mut g = GltfWriter::new();
    let positions = [[-1.0, -1.0, 0.0], [1.0, -1.0, 0.0], [1.0, 1.0, 0.0], [-1.0, 1.0, 0.0]];
    let primitive = g.primitive(&positions, Some(&[[0.0, 0.0, 1.0]; 4]), Some(&[0, 1, 2, 0, 2, 3]));
    let mesh = g.mesh(vec![primitive]);
    g.root(json!({"mesh": mesh}));
    g.write(dir, "lightless", Container::Embedded)
}

#[test]
fn a_scene_without_lights_is_lit_by_the_default_rig_and_says_so_once() {
    let dir = tempfile::tempdir().unwrap();
    let scene = lightless(dir.path());
    let out = dir.path().join("out.exr");
    let (code, lines, image) = render(&scene, &out, &[]);
    assert_eq!(code, 0, "{lines:?}");
    assert_eq!(lines.len(), 2, "{lines:?}");
    assert!(lines[0].starts_with("illume: the scene has no lights: using the default rig"), "{lines:?}");
    assert!(lines[1].contains("2 lights"), "{lines:?}");
    let lit = image.unwrap();
    assert!(lit.iter().cloned().fold(0.0, f32::max) > 0.5, "the rig lights nothing");

    // --lights scene: as the file says, unlit (black on black), and no notice.
    let (code, lines, image) = render(&scene, &out, &["--lights", "scene"]);
    assert!(code == 0 && lines.len() == 1 && lines[0].contains("0 lights"), "{lines:?}");
    assert!(image.unwrap().iter().all(|&v| v == 0.0));

    // --lights none with --ambient: ka·Ia on the quad (ka = 1 for glTF's default material), the
    // --background elsewhere.
    let (code, lines, image) = render(&scene, &out, &["--lights", "none", "--ambient", "0.5", "--background", "0,0.25,1"]);
    assert!(code == 0 && lines.len() == 1, "{lines:?}");
    let pixels: Vec<&[f32]> = image.as_deref().unwrap().chunks(3).collect();
    let quad = pixels.iter().filter(|p| **p == [0.5, 0.5, 0.5]).count();
    let sky = pixels.iter().filter(|p| **p == [0.0, 0.25, 1.0]).count();
    assert!(quad > 100 && sky > 100 && quad + sky == pixels.len(), "quad {quad}, sky {sky} of {}", pixels.len());

    // An added light replaces the rig: no notice, one light, lit.
    let (code, lines, image) = render(&scene, &out, &["--light", "directional,dir=0,0,-1,intensity=0.5"]);
    assert!(code == 0 && lines.len() == 1 && lines[0].contains("1 lights"), "{lines:?}");
    let max = image.unwrap().iter().cloned().fold(0.0, f32::max);
    assert!((max - 0.5).abs() < 0.05, "max {max}");
}

#[test]
fn exposure_scales_the_written_image_by_powers_of_two() {
    let dir = tempfile::tempdir().unwrap();
    let default_scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/default.gltf");
    let out = dir.path().join("out.exr");
    let (_, lines, plain) = render(&default_scene, &out, &[]);
    let plain = plain.unwrap_or_else(|| panic!("{lines:?}"));
    let (_, _, bright) = render(&default_scene, &out, &["--exposure", "1"]);
    let (_, _, dark) = render(&default_scene, &out, &["--exposure", "-2"]);
    let (bright, dark) = (bright.unwrap(), dark.unwrap());
    assert!(plain.iter().any(|&v| v > 0.1), "the default scene is black");
    for ((p, b), d) in plain.iter().zip(&bright).zip(&dark) {
        assert_eq!((2.0 * p).to_bits(), b.to_bits(), "+1 EV: {p} → {b}");
        assert_eq!((0.25 * p).to_bits(), d.to_bits(), "-2 EV: {p} → {d}");
    }
}

#[test]
fn look_at_is_the_long_camera_flags_in_one() {
    let dir = tempfile::tempdir().unwrap();
    let scene = lightless(dir.path());
    let out = dir.path().join("out.exr");
    let (_, lines, long) =
        render(&scene, &out, &["--camera-eye", "0.5,-1,2", "--camera-target", "0,0,0", "--camera-up", "0,0,1", "--yfov", "50"]);
    let long = long.unwrap_or_else(|| panic!("{lines:?}"));
    let (_, _, short) = render(&scene, &out, &["--look-at", "0.5,-1,2:0,0,0:0,0,1", "--yfov", "50"]);
    let (_, _, framed) = render(&scene, &out, &[]);
    assert_eq!(long, short.unwrap());
    assert_ne!(long, framed.unwrap(), "the camera flags changed nothing");
}

#[test]
fn flat_or_gouraud_shading_of_a_textured_scene_says_it_draws_the_factors() {
    let dir = tempfile::tempdir().unwrap();
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/examples/textured.gltf");
    let out = dir.path().join("out.png");
    for (shading, warned) in [("flat", true), ("gouraud", true), ("phong", false), ("auto", false)] {
        let (code, lines, _) = render(&scene, &out, &["--shading", shading, "--force"]);
        assert_eq!(code, 0, "{shading}: {lines:?}");
        let warnings: Vec<&String> = lines.iter().filter(|l| l.starts_with("illume: warning:")).collect();
        if warned {
            assert_eq!(warnings.len(), 1, "{shading}: {lines:?}");
            assert!(
                warnings[0].contains(&format!("drawn with {shading} shading")) && warnings[0].contains("3 more meshes"),
                "{warnings:?}"
            );
        } else {
            assert!(warnings.is_empty(), "{shading}: {lines:?}");
        }
    }
}
