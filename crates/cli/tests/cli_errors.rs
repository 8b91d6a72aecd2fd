//! Bad input at the command line: every case exits non-zero with one line naming the problem, never
//! panics, and leaves no output file behind.

use std::path::Path;
use std::process::Command;

fn illume(args: &[&str]) -> (i32, String) {
    // With validation: a run that draws a validation message fails.
    let out = Command::new(env!("CARGO_BIN_EXE_illume"))
        .args(args)
        .env("ILLUME_VALIDATION", "1")
        .output()
        .expect("run the illume binary");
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

fn default_scene() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/default.gltf")
}

#[test]
fn parser_errors_keep_the_name_the_values_and_the_suggestion() {
    let (code, stderr) = illume(&["render"]);
    assert_eq!(code, 2);
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    assert!(stderr.contains("not provided") && stderr.contains("--output"), "{stderr}");
    let (_, stderr) = illume(&["render", "-o", "x.png", "--specular", "glosy"]);
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    assert!(stderr.contains("possible values: blinn-phong, phong"), "{stderr}");
    let (_, stderr) = illume(&["render", "-o", "x.png", "--shadng", "flat"]);
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    assert!(stderr.contains("'--shadng'") && stderr.contains("--shading"), "{stderr}");
}

#[test]
fn device_and_driver_messages_are_plain() {
    let d = default_scene();
    expect_failure(Some(&d), &["--device", "nvidia"], "out.png", &["'nvidia'", "llvmpipe"]);
    let (_, stderr) = illume(&["render", "-o", "/nonexistent/x.png", "--device", "nvidia"]);
    assert!(!stderr.contains("Name(") && !stderr.contains("(\""), "debug formatting: {stderr}");
    // No driver at all: the loader says "incompatible driver"; the message says what to install.
    let out = Command::new(env!("CARGO_BIN_EXE_illume"))
        .args(["info"])
        .env("VK_DRIVER_FILES", "/nonexistent/icd.json")
        .env("VK_ICD_FILENAMES", "/nonexistent/icd.json")
        .output()
        .expect("run illume");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_ne!(out.status.code(), Some(0));
    assert!(stderr.contains("install mesa-vulkan-drivers") && stderr.lines().count() == 1, "{stderr}");
}

/// A one-quad scene (`scene.gltf` + `quad.bin` in `dir`) whose buffer URI and mesh name are given.
fn quad_scene(dir: &Path, uri: &str, mesh_name: &str) -> std::path::PathBuf {
    let positions: [[f32; 3]; 4] = [[-1.0, -1.0, 0.0], [1.0, -1.0, 0.0], [1.0, 1.0, 0.0], [-1.0, 1.0, 0.0]];
    let mut bin: Vec<u8> = positions.iter().flatten().flat_map(|x| x.to_le_bytes()).collect();
    bin.extend([0u32, 1, 2, 0, 2, 3].iter().flat_map(|i| i.to_le_bytes()));
    let json = serde_json::json!({
        "asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}],
        "meshes": [{"name": mesh_name, "primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3"},
            {"bufferView": 1, "componentType": 5125, "count": 6, "type": "SCALAR"}
        ],
        "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 48}, {"buffer": 0, "byteOffset": 48, "byteLength": 24}],
        "buffers": [{"byteLength": bin.len(), "uri": uri}]
    });
    std::fs::write(dir.join("quad.bin"), &bin).unwrap();
    std::fs::write(dir.parent().unwrap().join("quad.bin"), &bin).unwrap();
    let path = dir.join("scene.gltf");
    std::fs::write(&path, json.to_string()).unwrap();
    path
}

#[test]
fn the_path_policy_at_the_command_line() {
    let top = tempfile::tempdir().unwrap();
    let dir = top.path().join("scene");
    std::fs::create_dir(&dir).unwrap();
    let scene = quad_scene(&dir, "../quad.bin", "Quad");
    expect_failure(Some(&scene), &[], "out.png", &["buffer 0", "'../quad.bin'", "--allow-outside-paths"]);
    let out = top.path().join("out.png");
    let (code, stderr) = illume(&[
        "render",
        scene.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--width",
        "32",
        "--height",
        "24",
        "--allow-outside-paths",
    ]);
    assert_eq!(code, 0, "{stderr}");
    expect_failure(Some(&scene), &["--max-file-size", "100"], "out.png", &["100-byte limit"]);
    // Devices and FIFOs as the scene: refused at once, no read (a FIFO would block forever).
    expect_failure(Some(Path::new("/dev/zero")), &[], "out.png", &["/dev/zero", "not a regular file"]);
    let fifo = top.path().join("scene.fifo");
    assert!(Command::new("mkfifo").arg(&fifo).status().unwrap().success());
    expect_failure(Some(&fifo), &[], "out.png", &["a FIFO"]);
}

#[test]
fn names_are_escaped_in_explain() {
    let top = tempfile::tempdir().unwrap();
    let scene = quad_scene(top.path(), "quad.bin", "\u{1b}[2Jwipe");
    let out = top.path().join("out.png");
    let run = Command::new(env!("CARGO_BIN_EXE_illume"))
        .args(["render", scene.to_str().unwrap(), "-o", out.to_str().unwrap(), "--width", "32", "--height", "24"])
        .args(["--shading", "auto", "--explain"])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&run.stdout);
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    assert!(stdout.contains(r"'\u{1b}[2Jwipe'") && !stdout.contains('\u{1b}'), "{stdout:?}");
}

#[test]
fn the_output_policy() {
    let top = tempfile::tempdir().unwrap();
    let d = top.path();
    // The input named like an image: never replaced, even with --force.
    let scene = d.join("scene.png");
    std::fs::copy(default_scene(), &scene).unwrap();
    let before = std::fs::read(&scene).unwrap();
    for force in [false, true] {
        let mut args = vec!["render", scene.to_str().unwrap(), "-o", scene.to_str().unwrap(), "--width", "32", "--height", "24"];
        if force {
            args.push("--force");
        }
        let (code, stderr) = illume(&args);
        assert_ne!(code, 0);
        assert!(stderr.contains("never replaces its input") && stderr.lines().count() == 1, "{stderr}");
    }
    assert_eq!(std::fs::read(&scene).unwrap(), before);
    // A symbolic link: refused; --force replaces the link, not its target.
    let target = d.join("target.png");
    std::fs::write(&target, b"keep").unwrap();
    let link = d.join("link.png");
    std::os::unix::fs::symlink(&target, &link).unwrap();
    let args = ["render", "-o", link.to_str().unwrap(), "--width", "32", "--height", "24"];
    let (code, stderr) = illume(&args);
    assert!(code != 0 && stderr.contains("symbolic link"), "{stderr}");
    let (code, stderr) = illume(&[&args[..], &["--force"]].concat());
    assert_eq!(code, 0, "{stderr}");
    assert_eq!(std::fs::read(&target).unwrap(), b"keep");
    assert!(!std::fs::symlink_metadata(&link).unwrap().file_type().is_symlink());
    // The umask decides a new file's mode.
    let out = d.join("umask.png");
    let script =
        format!("umask 077; exec '{}' render -o '{}' --width 32 --height 24", env!("CARGO_BIN_EXE_illume"), out.display());
    let status = Command::new("sh").args(["-c", &script]).status().unwrap();
    assert!(status.success());
    use std::os::unix::fs::PermissionsExt;
    assert_eq!(std::fs::metadata(&out).unwrap().permissions().mode() & 0o777, 0o600);
}

#[test]
fn a_file_the_user_may_not_write_is_not_replaced() {
    use std::os::unix::fs::PermissionsExt;
    use std::os::unix::process::CommandExt;
    let top = tempfile::tempdir().unwrap();
    // A folder anyone may write, holding a read-only file: as in a shared output folder.
    std::fs::set_permissions(top.path(), std::fs::Permissions::from_mode(0o777)).unwrap();
    let out = top.path().join("theirs.png");
    std::fs::write(&out, b"not yours").unwrap();
    std::fs::set_permissions(&out, std::fs::Permissions::from_mode(0o444)).unwrap();
    let run = |force: bool| {
        let mut c = Command::new(env!("CARGO_BIN_EXE_illume"));
        c.args(["render", "-o", out.to_str().unwrap(), "--width", "32", "--height", "24"]);
        if force {
            c.arg("--force");
        }
        // As root every file is writable: run as nobody, for whom the root-owned 0444 file is not.
        if rustix::process::geteuid().is_root() {
            c.uid(65534).gid(65534);
        }
        c.output().unwrap()
    };
    let refused = run(false);
    let stderr = String::from_utf8_lossy(&refused.stderr);
    assert!(!refused.status.success() && stderr.contains("may not write it (--force replaces it)"), "{stderr}");
    assert_eq!(std::fs::read(&out).unwrap(), b"not yours");
    let _ = run(true);
}

/// Renders a large EXR, sends `signal` once the temporary file appears (during encoding), and
/// checks that the process ended by that signal and left nothing behind.
fn interrupted_while_encoding(signal: &str, number: i32) {
    use std::os::unix::process::ExitStatusExt;
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("big.exr");
    let mut child = Command::new(env!("CARGO_BIN_EXE_illume"))
        .args(["render", "-o", out.to_str().unwrap(), "--width", "4096", "--height", "4096"])
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let started = std::time::Instant::now();
    let tmp = loop {
        let found =
            std::fs::read_dir(dir.path()).unwrap().flatten().find(|e| e.file_name().to_string_lossy().starts_with(".illume-"));
        if let Some(e) = found {
            break e.path();
        }
        assert!(child.try_wait().unwrap().is_none(), "illume ended before writing");
        assert!(started.elapsed().as_secs() < 120, "no temporary file after 2 minutes");
        std::thread::sleep(std::time::Duration::from_millis(2));
    };
    assert!(Command::new("kill").args([signal, &child.id().to_string()]).status().unwrap().success());
    let status = child.wait().unwrap();
    assert_eq!(status.signal(), Some(number), "{status:?}");
    assert!(!tmp.exists(), "{} left behind", tmp.display());
    let left: Vec<_> = std::fs::read_dir(dir.path()).unwrap().flatten().map(|e| e.file_name()).collect();
    assert!(left.is_empty(), "left behind: {left:?}");
}

#[test]
fn sigterm_during_encoding_removes_the_temporary() {
    interrupted_while_encoding("-TERM", 15);
}

#[test]
fn sigint_during_encoding_removes_the_temporary() {
    interrupted_while_encoding("-INT", 2);
}

#[test]
fn views_the_gpu_cannot_render_are_errors_naming_the_value() {
    let top = tempfile::tempdir().unwrap();
    let half = 1e8f32;
    let positions: [[f32; 3]; 4] = [[-half, -half, 0.0], [half, -half, 0.0], [half, half, 0.0], [-half, half, 0.0]];
    let mut bin: Vec<u8> = positions.iter().flatten().flat_map(|x| x.to_le_bytes()).collect();
    bin.extend([0u32, 1, 2, 0, 2, 3].iter().flat_map(|i| i.to_le_bytes()));
    let json = serde_json::json!({
        "asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0, 1]}],
        "nodes": [{"mesh": 0}, {"camera": 0, "translation": [0, 0, 2]}],
        "cameras": [{"type": "perspective", "perspective": {"yfov": 0.8, "znear": 0.1}}],
        "meshes": [{"name": "Huge", "primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3"},
            {"bufferView": 1, "componentType": 5125, "count": 6, "type": "SCALAR"}
        ],
        "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 48}, {"buffer": 0, "byteOffset": 48, "byteLength": 24}],
        "buffers": [{"byteLength": bin.len(), "uri": "huge.bin"}]
    });
    std::fs::write(top.path().join("huge.bin"), &bin).unwrap();
    let scene = top.path().join("huge.gltf");
    std::fs::write(&scene, json.to_string()).unwrap();
    expect_failure(Some(&scene), &[], "out.png", &["mesh 0 'huge' primitive 0", "image half-widths", "move the camera back"]);
}

#[test]
fn bad_lighting_and_camera_options_fail_cleanly() {
    let s = Some(default_scene());
    let s = s.as_deref();
    for (flags, words) in [
        (&["--lights", "all"][..], &["all", "--lights"][..]),
        (&["--light", "point"], &["--light", "pos=X,Y,Z"]),
        (&["--light", "directional,dir=0,-1"], &["dir=0,-1", "3 numbers"]),
        (&["--light", "directional,dir=0,-1,0,intensity=-2"], &["intensity=-2"]),
        (&["--light", "area,pos=0,0,0"], &["area"]),
        (&["--light", "spot,pos=0,1,0,dir=0,-1,0,outer=120"], &["outer=120"]),
        (&["--ambient", "-0.1"], &["--ambient", ">= 0"]),
        (&["--background", "1,2"], &["--background", "got 2"]),
        (&["--exposure", "nan"], &["--exposure"]),
        (&["--exposure", "1e9"], &["--exposure"]),
        (&["--camera-eye", "0,0"], &["--camera-eye", "got 2"]),
        (&["--camera-target", "a,b,c"], &["--camera-target", "'a'"]),
        (&["--yfov", "200"], &["--yfov 200"]),
        (&["--look-at", "0,1,5"], &["--look-at", "EYE:TARGET"]),
        (&["--look-at", "0,1,5:0,0,0", "--camera-eye", "1,1,1"], &["--look-at", "--camera-eye"]),
        (&["--camera-eye", "0,5,0", "--camera-target", "0,0,0"], &["parallel"]),
    ] {
        expect_failure(s, flags, "out.png", words);
    }
}

#[test]
fn times_that_cannot_be_sampled_and_unknown_animations_fail_cleanly() {
    let default_scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/default.gltf");
    let s = Some(default_scene.as_path());
    expect_failure(s, &["--time", "nan"], "out.png", &["--time", "NaN must be a finite number of seconds >= 0"]);
    expect_failure(s, &["--time=-1"], "out.png", &["--time", "-1 must be"]);
    expect_failure(s, &["--time", "inf"], "out.png", &["--time", "inf must be"]);
    expect_failure(s, &["--time", "soon"], "out.png", &["--time", "expected a number of seconds"]);
    expect_failure(s, &["--time", "1", "--animation", "walk"], "out.png", &["animation 'walk' does not exist", "no animations"]);
    expect_failure(s, &["--animation", "0"], "out.png", &["--time"]);
}

#[test]
fn bad_device_profiles_fail_cleanly() {
    let inputs = tempfile::tempdir().unwrap();
    let missing = inputs.path().join("missing.json");
    expect_failure(None, &["--device-profile", missing.to_str().unwrap()], "out.png", &["device profile", "no such file"]);
    let garbage = write(inputs.path(), "garbage.json", b"{\"capabilities\": [1, 2");
    expect_failure(None, &["--device-profile", garbage.to_str().unwrap()], "out.png", &["device profile", "not valid JSON"]);
    let no_caps = write(inputs.path(), "empty.json", b"{}");
    expect_failure(None, &["--device-profile", no_caps.to_str().unwrap()], "out.png", &["no \"capabilities\""]);
    expect_failure(None, &["--device-profile", inputs.path().to_str().unwrap()], "out.png", &["not a regular file"]);
}

/// `illume ARGS` with `env` set, in `dir`: (exit code, stderr).
fn illume_in(dir: &Path, args: &[&str], env: &[(&str, &str)]) -> (i32, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_illume"))
        .args(args)
        .current_dir(dir)
        .env_remove("SLURM_ARRAY_TASK_ID")
        .env_remove("JOB_COMPLETION_INDEX")
        .envs(env.iter().copied())
        .output()
        .expect("run the illume binary");
    (out.status.code().unwrap_or(-1), String::from_utf8_lossy(&out.stderr).into_owned())
}

/// One line, exit `code`, no raw ESC or bidirectional override, and `shown` (the escaped name) in it.
fn assert_escaped(what: &str, (code, stderr): (i32, String), expected_code: i32, shown: &str) {
    assert_eq!(code, expected_code, "{what}: {stderr}");
    assert!(!stderr.contains('\u{1b}') && !stderr.contains('\u{202e}'), "{what}: a raw control character in {stderr:?}");
    assert_eq!(stderr.lines().count(), 1, "{what}: {stderr:?}");
    assert!(stderr.contains(shown), "{what}: {stderr:?} does not show {shown}");
}

#[test]
fn manifest_output_paths_are_escaped() {
    let dir = tempfile::tempdir().unwrap();
    let scene = default_scene();
    // Two orbit images into one file: the error quotes the output template.
    let job = serde_json::json!({"scene": scene, "output": "out/\u{1b}[2J\u{202e}gnp.png", "orbit": {"count": 2}});
    std::fs::write(dir.path().join("jobs.jsonl"), job.to_string()).unwrap();
    let result = illume_in(dir.path(), &["batch", "jobs.jsonl"], &[]);
    assert_escaped("an output template with ESC", result, 2, r"out/\u{1b}[2J\u{202e}gnp.png");
    assert!(!dir.path().join("out").exists(), "nothing is made");
}

#[test]
fn the_written_path_is_escaped_after_a_render() {
    let dir = tempfile::tempdir().unwrap();
    let scene = default_scene();
    let scene = scene.to_str().unwrap();
    let name = "\u{1b}[2J\u{202e}gnp.png";
    let result = illume_in(dir.path(), &["render", scene, "-o", name, "--width", "16", "--height", "12"], &[]);
    assert_escaped("a rendered output named with ESC", result, 0, r"\u{1b}[2J\u{202e}gnp.png");
    assert!(dir.path().join(name).is_file(), "the image is written under its own name");
}

#[test]
fn shard_variables_are_escaped() {
    let dir = tempfile::tempdir().unwrap();
    let job = serde_json::json!({"scene": default_scene(), "output": "out/a.png"});
    std::fs::write(dir.path().join("jobs.jsonl"), job.to_string()).unwrap();
    for (name, env) in [
        ("SLURM_ARRAY_TASK_ID", vec![("SLURM_ARRAY_TASK_ID", "\u{1b}]0;owned\u{7}"), ("SLURM_ARRAY_TASK_COUNT", "2")]),
        ("JOB_COMPLETION_INDEX", vec![("JOB_COMPLETION_INDEX", "\u{1b}]0;owned\u{7}"), ("ILLUME_SHARD_COUNT", "2")]),
        ("ILLUME_SHARD_COUNT", vec![("JOB_COMPLETION_INDEX", "0"), ("ILLUME_SHARD_COUNT", "\u{1b}]0;owned\u{7}")]),
    ] {
        let result = illume_in(dir.path(), &["batch", "jobs.jsonl"], &env);
        assert_escaped(name, result, 2, r"\u{1b}]0;owned\u{7}");
    }
    let result = illume_in(dir.path(), &["batch", "jobs.jsonl", "--shard", "\u{1b}[2J1/2"], &[]);
    assert_escaped("--shard", result, 2, r"\u{1b}[2J1/2");
}

#[test]
fn numbers_from_the_input_print_short() {
    let s = default_scene();
    let s = Some(s.as_path());
    expect_failure(s, &["--time=-1e-300"], "out.png", &["time -1e-300 must be"]);
    expect_failure(s, &["--exposure=-1e300"], "out.png", &["--exposure -1e300: must be"]);
    let dir = tempfile::tempdir().unwrap();
    let job = serde_json::json!({"scene": default_scene(), "output": "a.png", "tolerance": -1e-300});
    std::fs::write(dir.path().join("jobs.jsonl"), job.to_string()).unwrap();
    let (code, stderr) = illume_in(dir.path(), &["batch", "jobs.jsonl"], &[]);
    assert_eq!(code, 2, "{stderr}");
    assert!(stderr.contains("`tolerance` -1e-300 must be") && stderr.len() < 200, "{stderr:?}");
}

#[test]
fn a_device_limit_is_told_in_plain_words() {
    // 3000 point lights (288 KB of light data) on a profile that binds 64 KiB per storage buffer.
    let dir = tempfile::tempdir().unwrap();
    let mut profile: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/device-profiles/minimum.json"))
            .unwrap(),
    )
    .unwrap();
    profile["capabilities"]["vulkan13_minimum"]["properties"]["VkPhysicalDeviceProperties"]["limits"]["maxStorageBufferRange"] =
        serde_json::json!(65536);
    let profile_path = write(dir.path(), "small.json", profile.to_string().as_bytes());
    let mut scene: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(default_scene()).unwrap()).unwrap();
    let lights: Vec<_> = (0..3000).map(|_| serde_json::json!({"type": "point", "intensity": 1})).collect();
    scene["extensionsUsed"] = serde_json::json!(["KHR_lights_punctual"]);
    scene["extensions"] = serde_json::json!({"KHR_lights_punctual": {"lights": lights}});
    let first = scene["nodes"].as_array().unwrap().len();
    for i in 0..3000 {
        let node = serde_json::json!({"translation": [i % 10, 2, i / 10], "extensions": {"KHR_lights_punctual": {"light": i}}});
        scene["nodes"].as_array_mut().unwrap().push(node);
        scene["scenes"][0]["nodes"].as_array_mut().unwrap().push(serde_json::json!(first + i));
    }
    let scene_path = write(dir.path(), "lights.gltf", scene.to_string().as_bytes());
    let (code, stderr) = illume(&[
        "render",
        scene_path.to_str().unwrap(),
        "-o",
        dir.path().join("out.png").to_str().unwrap(),
        "--width",
        "64",
        "--height",
        "48",
        "--device-profile",
        profile_path.to_str().unwrap(),
    ]);
    assert_ne!(code, 0, "{stderr}");
    assert_eq!(stderr.lines().count(), 1, "{stderr:?}");
    assert!(stderr.contains("maxStorageBufferRange") && stderr.contains("frame lights"), "{stderr:?}");
    assert!(!stderr.contains(" { ") && !stderr.contains(": false"), "internal structures in {stderr:?}");
    assert!(!dir.path().join("out.png").exists());
}

#[test]
fn driver_paths_from_the_environment_are_escaped_in_info() {
    // Lavapipe's manifest, copied into a folder whose name holds an escape sequence.
    let dir = tempfile::tempdir().unwrap();
    let folder = dir.path().join("\u{1b}[2Jicd");
    std::fs::create_dir(&folder).unwrap();
    let system = Path::new("/usr/share/vulkan/icd.d");
    let lavapipe = std::fs::read_dir(system)
        .ok()
        .and_then(|d| {
            d.map(|e| e.unwrap().path()).find(|p| p.file_name().is_some_and(|n| n.to_string_lossy().starts_with("lvp_icd")))
        })
        .unwrap_or_else(|| panic!("no lavapipe manifest (lvp_icd*.json) in {}: install mesa-vulkan-drivers", system.display()));
    let icd = folder.join(lavapipe.file_name().unwrap());
    std::fs::copy(&lavapipe, &icd).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_illume"))
        .arg("info")
        .env("VK_DRIVER_FILES", &icd)
        .env_remove("VK_ICD_FILENAMES")
        .output()
        .expect("run the illume binary");
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!stdout.contains('\u{1b}') && !stderr.contains('\u{1b}'), "raw ESC in {stdout:?} {stderr:?}");
    assert!(stdout.contains(r"\u{1b}[2Jicd/lvp_icd"), "{stdout:?}");
}
