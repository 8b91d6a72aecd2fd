//! Bad input at the command line: every case exits non-zero with one line naming the problem, never
//! panics, and leaves no output file behind.

use std::path::Path;
use std::process::Command;

fn illume(args: &[&str]) -> (i32, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_illume")).args(args).output().expect("run the illume binary");
    (out.status.code().unwrap_or(-1), String::from_utf8_lossy(&out.stderr).into_owned())
}

/// Runs `illume render <scene> -o <dir>/out.png <extra>` and checks the failure contract.
fn expect_failure(scene: Option<&Path>, extra: &[&str], output_name: &str, must_mention: &[&str]) {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join(output_name);
    let out_s = out.to_str().unwrap().to_string();
    let mut args = vec!["render"];
    let scene_s;
    if let Some(s) = scene {
        scene_s = s.to_str().unwrap().to_string();
        args.push(&scene_s);
    }
    args.extend(["-o", &out_s]);
    if !extra.contains(&"--width") {
        args.extend(["--width", "64", "--height", "48"]);
    }
    args.extend(extra);
    let (code, stderr) = illume(&args);
    let what = format!("illume {}", args.join(" "));
    assert_ne!(code, 0, "{what} succeeded");
    assert!(!stderr.contains("panicked"), "{what} panicked: {stderr}");
    let lines: Vec<&str> = stderr.lines().filter(|l| !l.trim().is_empty()).collect();
    assert_eq!(lines.len(), 1, "{what}: expected one line of error, got:\n{stderr}");
    for word in must_mention {
        assert!(lines[0].to_lowercase().contains(&word.to_lowercase()), "{what}: error '{}' does not mention '{word}'", lines[0]);
    }
    let left: Vec<_> = std::fs::read_dir(dir.path()).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert!(left.is_empty(), "{what} left files behind: {left:?}");
}

fn write(dir: &Path, name: &str, bytes: &[u8]) -> std::path::PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, bytes).unwrap();
    p
}

#[test]
fn bad_scene_files_fail_cleanly() {
    let inputs = tempfile::tempdir().unwrap();
    expect_failure(Some(&inputs.path().join("missing.gltf")), &[], "out.png", &["missing.gltf"]);
    expect_failure(
        Some(&write(inputs.path(), "garbage.glb", &[0x13, 0x37, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9])),
        &[],
        "out.png",
        &["garbage.glb"],
    );
    expect_failure(
        Some(&write(inputs.path(), "malformed.gltf", b"{\"asset\": {\"version\": \"2.0\"}, \"nodes\": [")),
        &[],
        "out.png",
        &["malformed.gltf"],
    );
    expect_failure(Some(&write(inputs.path(), "text.gltf", b"this is not json")), &[], "out.png", &["text.gltf"]);
}

#[test]
fn bad_options_fail_cleanly() {
    let default_scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/default.gltf");
    let s = Some(default_scene.as_path());
    expect_failure(s, &["--width", "0"], "out.png", &["resolution"]);
    expect_failure(s, &["--width", "100000"], "out.png", &["resolution"]);
    expect_failure(s, &["--camera", "no-such-camera"], "out.png", &["camera", "no-such-camera"]);
    expect_failure(s, &["--camera", "99"], "out.png", &["camera", "99"]);
    expect_failure(s, &[], "out.tiff", &["format"]);
    // Argument errors from the parser are one line too.
    expect_failure(s, &["--width", "wide"], "out.png", &["width"]);
    expect_failure(s, &["--specular", "glossy"], "out.png", &["glossy"]);
}

#[test]
fn an_unwritable_output_leaves_nothing() {
    // The output directory does not exist: the renderer must fail when writing, with no stray file.
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("no/such/dir/out.png");
    let (code, stderr) = illume(&["render", "-o", out.to_str().unwrap(), "--width", "32", "--height", "24", "--validation"]);
    assert_ne!(code, 0);
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    // It must be the write that failed (after a real render), not Vulkan being absent.
    assert!(stderr.contains("no/such/dir") && !stderr.contains("vulkan:"), "expected an output error, got: {stderr}");
    assert!(std::fs::read_dir(dir.path()).unwrap().next().is_none());
}
