//! What `illume batch --json` says of each image, read by a pipeline without guessing: every file
//! the image wrote by name, paths without `./` or detours, times to the microsecond, a notice
//! once per scene, and a failed image's error naming its manifest and line.

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn illume(cwd: &Path) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_illume"));
    c.current_dir(cwd).env("ILLUME_VALIDATION", "1").env("ILLUME_PIPELINE_CACHE", "off");
    c
}

fn scene() -> PathBuf {
    std::fs::canonicalize(Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/default.gltf")).unwrap()
}

fn write_manifest(path: &Path, jobs: &[Value]) {
    std::fs::create_dir_all(path.parent().unwrap()).unwrap();
    std::fs::write(path, jobs.iter().map(Value::to_string).collect::<Vec<_>>().join("\n")).unwrap();
}

/// The image lines of a run, sorted by index (they come as the workers finish).
fn image_lines(out: &Output) -> Vec<Value> {
    let mut lines: Vec<Value> = String::from_utf8_lossy(&out.stdout)
        .lines()
        .map(|l| serde_json::from_str::<Value>(l).unwrap())
        .filter(|v| v.get("index").is_some())
        .collect();
    lines.sort_by_key(|l| l["index"].as_u64());
    lines
}

fn run_ok(cmd: &mut Command) -> Output {
    let out = cmd.output().unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    out
}

fn files(line: &Value) -> Vec<(String, String)> {
    let map = line["files"].as_object().unwrap_or_else(|| panic!("no files map: {line}"));
    map.iter().map(|(k, v)| (k.clone(), v.as_str().unwrap().to_string())).collect()
}

fn pairs(list: &[(&str, &str)]) -> Vec<(String, String)> {
    let mut v: Vec<(String, String)> = list.iter().map(|(a, b)| (a.to_string(), b.to_string())).collect();
    v.sort();
    v
}

#[test]
fn the_files_map_names_every_file_an_image_wrote() {
    let dir = tempfile::tempdir().unwrap();
    let jobs = [
        // A PNG with its AOVs in a multi-layer EXR beside it, and both depth sidecars.
        serde_json::json!({ "scene": scene(), "output": "out/a.png", "aov": ["depth", "normal"],
                            "depth-png16": 1000, "depth-npy": true, "width": 32, "height": 24 }),
        // An EXR output: the lit image is its first layer, the AOVs the others.
        serde_json::json!({ "scene": scene(), "output": "out/b.exr", "aov": ["depth", "mesh"], "width": 32, "height": 24 }),
        // One file per AOV.
        serde_json::json!({ "scene": scene(), "output": "out/c.png", "aov": ["albedo", "position"],
                            "aov-output": "out/c-{aov}.exr", "width": 32, "height": 24 }),
    ];
    write_manifest(&dir.path().join("jobs.jsonl"), &jobs);
    let out = run_ok(illume(dir.path()).args(["batch", "jobs.jsonl", "--json"]));
    let lines = image_lines(&out);
    assert_eq!(lines.len(), 3);
    let expected = [
        pairs(&[
            ("color", "out/a.png"),
            ("depth", "out/a.aov.exr"),
            ("normal", "out/a.aov.exr"),
            ("depth_png16", "out/a.depth.png"),
            ("depth_npy", "out/a.depth.npy"),
        ]),
        pairs(&[("color", "out/b.exr"), ("beauty", "out/b.exr"), ("depth", "out/b.exr"), ("mesh", "out/b.exr")]),
        pairs(&[("color", "out/c.png"), ("albedo", "out/c-albedo.exr"), ("position", "out/c-position.exr")]),
    ];
    for (line, want) in lines.iter().zip(expected) {
        let mut got = files(line);
        got.sort();
        assert_eq!(got, want, "{line}");
        for (_, path) in &got {
            assert!(dir.path().join(path).is_file(), "{path} is named but not written: {line}");
        }
        assert_eq!(line["output"], line["files"]["color"], "{line}");
    }
    // Every file in out/ is named by some line.
    let mut named: Vec<String> = lines.iter().flat_map(|l| files(l).into_iter().map(|(_, p)| p)).collect();
    named.sort();
    named.dedup();
    let mut written: Vec<String> = std::fs::read_dir(dir.path().join("out"))
        .unwrap()
        .map(|e| format!("out/{}", e.unwrap().file_name().to_string_lossy()))
        .collect();
    written.sort();
    assert_eq!(named, written);
}

#[test]
fn paths_are_as_written_from_the_current_folder_else_joined_without_detours() {
    let dir = tempfile::tempdir().unwrap();
    // A manifest in the current folder: the output as written, the scene as written.
    std::fs::copy(scene(), dir.path().join("s.gltf")).unwrap();
    let job = serde_json::json!({ "scene": "s.gltf", "output": "out/x.png", "width": 16, "height": 16 });
    write_manifest(&dir.path().join("jobs.jsonl"), &[job]);
    let out = run_ok(illume(dir.path()).args(["batch", "jobs.jsonl", "--json"]));
    let line = &image_lines(&out)[0];
    assert_eq!(line["output"], "out/x.png", "{line}");
    assert_eq!(line["files"]["color"], "out/x.png", "{line}");
    assert_eq!(line["scene"], "s.gltf", "{line}");
    // A manifest in a subfolder naming files above it: the joined path, `.` and `x/..` folded away.
    let job = serde_json::json!({ "scene": "../s.gltf", "output": "../out/y.png", "width": 16, "height": 16 });
    write_manifest(&dir.path().join("sub/jobs.jsonl"), &[job]);
    let out = run_ok(illume(dir.path()).args(["batch", "./sub/jobs.jsonl", "--json"]));
    let line = &image_lines(&out)[0];
    assert_eq!(line["output"], "out/y.png", "{line}");
    assert_eq!(line["files"]["color"], "out/y.png", "{line}");
    assert_eq!(line["scene"], "s.gltf", "{line}");
    assert!(dir.path().join("out/y.png").is_file());
    // An absolute manifest path: absolute paths, still without detours.
    let manifest = dir.path().join("sub/jobs.jsonl");
    let out = run_ok(illume(dir.path()).args(["batch", manifest.to_str().unwrap(), "--json", "--force"]));
    let line = &image_lines(&out)[0];
    assert_eq!(line["output"].as_str().unwrap(), dir.path().join("out/y.png").to_str().unwrap(), "{line}");
}

#[test]
fn times_are_numbers_to_the_microsecond() {
    let dir = tempfile::tempdir().unwrap();
    let job = serde_json::json!({ "scene": scene(), "output": "out/{camera}.png", "orbit": { "count": 4 },
                                  "width": 32, "height": 24 });
    write_manifest(&dir.path().join("jobs.jsonl"), &[job]);
    let out = run_ok(illume(dir.path()).args(["batch", "jobs.jsonl", "--json"]));
    let text = String::from_utf8_lossy(&out.stdout);
    let mut checked = 0;
    for line in text.lines() {
        let v: Value = serde_json::from_str(line).unwrap();
        let Some(ms) = v.get("ms") else { continue };
        for (phase, t) in ms.as_object().unwrap() {
            assert!(t.is_number(), "ms.{phase} is not a number: {line}");
            // The number as the line writes it, not as a float reads back.
            let raw = serde_json::to_string(t).unwrap();
            let decimals = raw.split_once('.').map_or(0, |(_, d)| d.len());
            assert!(!raw.contains('e') && decimals <= 3, "ms.{phase} = {raw}: more than 3 decimals in {line}");
            checked += 1;
        }
    }
    assert_eq!(checked, 4 * 7, "{text}");
    let summary = text.lines().last().unwrap();
    let v: Value = serde_json::from_str(summary).unwrap();
    let raw = v["summary"]["seconds"].to_string();
    assert!(raw.split_once('.').map_or(0, |(_, d)| d.len()) <= 6, "{summary}");
}

/// A copy of the default scene without its lights (the default rig then lights it).
fn unlit(path: &Path) {
    let mut doc: Value = serde_json::from_str(&std::fs::read_to_string(scene()).unwrap()).unwrap();
    doc.as_object_mut().unwrap().remove("extensions");
    doc.as_object_mut().unwrap().remove("extensionsUsed");
    for node in doc["nodes"].as_array_mut().unwrap() {
        node.as_object_mut().unwrap().remove("extensions");
    }
    std::fs::write(path, doc.to_string()).unwrap();
}

#[test]
fn the_default_rig_notice_is_given_once_per_scene() {
    let dir = tempfile::tempdir().unwrap();
    unlit(&dir.path().join("a.gltf"));
    unlit(&dir.path().join("b.gltf"));
    let jobs = [
        serde_json::json!({ "scene": "a.gltf", "output": "out/a-{camera}.png", "orbit": { "count": 3 }, "width": 16, "height": 16 }),
        serde_json::json!({ "scene": "b.gltf", "output": "out/b-{camera}.png", "orbit": { "count": 2 }, "width": 16, "height": 16 }),
    ];
    write_manifest(&dir.path().join("jobs.jsonl"), &jobs);
    let out = run_ok(illume(dir.path()).args(["batch", "jobs.jsonl", "--json"]));
    let lines = image_lines(&out);
    assert_eq!(lines.len(), 5);
    let rig = |l: &Value| l["notices"].as_array().unwrap().iter().filter(|n| n.as_str().unwrap().contains("default rig")).count();
    // The first image of each scene (index 0 and 3) says it, no other.
    assert_eq!(lines.iter().map(rig).collect::<Vec<_>>(), [1, 0, 0, 1, 0], "{lines:?}");
    // And once per scene on standard error without --json.
    let out = run_ok(illume(dir.path()).args(["batch", "jobs.jsonl", "--force"]));
    let stderr = String::from_utf8_lossy(&out.stderr);
    let said: Vec<&str> = stderr.lines().filter(|l| l.contains("default rig")).collect();
    assert_eq!(said.len(), 2, "{stderr}");
    assert!(said[0].contains("a.gltf") && said[1].contains("b.gltf"), "{stderr}");
}

#[test]
fn a_failed_images_error_names_its_manifest_and_line() {
    let dir = tempfile::tempdir().unwrap();
    let jobs = [
        serde_json::json!({ "scene": scene(), "output": "out/good.png", "width": 16, "height": 16 }),
        serde_json::json!({ "scene": scene(), "output": "out/bad.png", "camera": "nope", "width": 16, "height": 16 }),
    ];
    write_manifest(&dir.path().join("jobs.jsonl"), &jobs);
    let out = illume(dir.path()).args(["batch", "jobs.jsonl", "--json"]).output().unwrap();
    assert_eq!(out.status.code(), Some(1), "{}", String::from_utf8_lossy(&out.stderr));
    let lines = image_lines(&out);
    assert_eq!(lines[1]["status"], "failed", "{lines:?}");
    let message = lines[1]["error"]["message"].as_str().unwrap();
    assert!(message.starts_with("jobs.jsonl line 2: ") && message.contains("nope"), "{message}");
    let out = illume(dir.path()).args(["batch", "jobs.jsonl", "--force"]).output().unwrap();
    assert_eq!(out.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&out.stderr);
    let failed: Vec<&str> = stderr.lines().filter(|l| l.contains("error")).collect();
    assert_eq!(failed.len(), 1, "{stderr}");
    assert!(failed[0].starts_with("illume: jobs.jsonl line 2: image 1 (out/bad.png): options error: "), "{stderr}");
}
