//! Every file the command line writes follows the output policy (src/output.rs), not only `-o`:
//! `profile --json/--csv/--trace` and `batch --trace` never replace the input scene, the manifest or
//! the batch's own images, never write through a symbolic link or over a FIFO or device node without
//! `--force` (a FIFO or device node not even then), and a new file gets the mode the umask gives.
//! Output folders are checked before the scene is read, and a batch job whose AOV write fails
//! leaves none of its files.

use std::os::unix::fs::{FileTypeExt, PermissionsExt};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::Duration;

fn illume() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_illume"));
    c.env("ILLUME_VALIDATION", "1").env("ILLUME_PIPELINE_CACHE", "off");
    c
}

/// Runs `command`, failing the test if it has not ended after a minute (a FIFO opened for writing
/// blocks until a reader comes).
fn run(command: &mut Command) -> Output {
    let child = command.stdout(std::process::Stdio::piped()).stderr(std::process::Stdio::piped()).spawn().unwrap();
    let pid = child.id();
    let (send, receive) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let _ = send.send(child.wait_with_output());
    });
    match receive.recv_timeout(Duration::from_secs(60)) {
        Ok(out) => out.unwrap(),
        Err(_) => {
            let _ = Command::new("kill").arg("-9").arg(pid.to_string()).status();
            panic!("illume did not finish within a minute (blocked on a FIFO?)");
        }
    }
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// A copy of the default scene in `dir`.
fn scene(dir: &Path) -> PathBuf {
    let path = dir.join("scene.gltf");
    std::fs::copy(Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/default.gltf"), &path).unwrap();
    path
}

/// `illume profile SCENE --frames 1 ...` at a small size.
fn profile(scene: &Path, extra: &[&std::ffi::OsStr]) -> Command {
    let mut c = illume();
    c.arg("profile").arg(scene).args(["--width", "24", "--height", "16", "--frames", "1", "--warmup", "0"]).args(extra);
    c
}

/// Asserts a refused write: exit non-zero, one line naming `words`, no panic.
fn assert_refused(out: &Output, words: &[&str]) {
    let err = stderr(out);
    assert!(!out.status.success(), "it succeeded: {err}");
    assert!(!err.contains("panicked"), "{err}");
    let lines: Vec<&str> = err.lines().filter(|l| !l.trim().is_empty()).collect();
    assert_eq!(lines.len(), 1, "not one line: {err}");
    for w in words {
        assert!(lines[0].contains(w), "'{}' does not say '{w}'", lines[0]);
    }
}

/// The special files the attack replaced: a FIFO, a symbolic link to a file, a character device
/// (a copy of /dev/null's and of /dev/full's, made in `dir`: the real ones are never put at risk).
fn specials(dir: &Path) -> Vec<(PathBuf, &'static str)> {
    let fifo = dir.join("fifo.json");
    assert!(Command::new("mkfifo").arg(&fifo).status().is_ok_and(|s| s.success()), "mkfifo failed");
    let target = dir.join("target.txt");
    std::fs::write(&target, b"keep").unwrap();
    let link = dir.join("link.json");
    std::os::unix::fs::symlink(&target, &link).unwrap();
    let mut all = vec![(fifo, "a FIFO"), (link, "symbolic link")];
    for (name, minor) in [("null.json", "3"), ("full.json", "7")] {
        let path = dir.join(name);
        let made = Command::new("mknod").arg(&path).args(["c", "1", minor]).status();
        assert!(made.is_ok_and(|s| s.success()), "this test makes device nodes with mknod, which needs root");
        all.push((path, "a device"));
    }
    all
}

/// Checks that each special file is still what it was.
fn assert_specials_kept(dir: &Path, specials: &[(PathBuf, &str)]) {
    for (path, what) in specials {
        let t = std::fs::symlink_metadata(path).unwrap().file_type();
        let kept = match *what {
            "a FIFO" => t.is_fifo(),
            "symbolic link" => t.is_symlink(),
            _ => t.is_char_device(),
        };
        assert!(kept, "{} ({what}) was replaced", path.display());
    }
    assert_eq!(std::fs::read(dir.join("target.txt")).unwrap(), b"keep", "written through the link");
}

#[test]
fn profile_side_outputs_never_replace_the_scene() {
    let dir = tempfile::tempdir().unwrap();
    let scene = scene(dir.path());
    let before = std::fs::read(&scene).unwrap();
    for flag in ["--json", "--csv", "--trace"] {
        for force in [false, true] {
            let mut args: Vec<&std::ffi::OsStr> = vec![flag.as_ref(), scene.as_os_str()];
            if force {
                args.push("--force".as_ref());
            }
            let out = run(&mut profile(&scene, &args));
            assert_refused(&out, &["never replaces its input"]);
            assert_eq!(std::fs::read(&scene).unwrap(), before, "{flag} replaced the scene (force {force})");
        }
    }
}

#[test]
fn profile_side_outputs_refuse_fifos_links_and_devices() {
    let dir = tempfile::tempdir().unwrap();
    let scene = scene(dir.path());
    let specials = specials(dir.path());
    for flag in ["--json", "--csv", "--trace"] {
        for (path, what) in &specials {
            let out = run(&mut profile(&scene, &[flag.as_ref(), path.as_os_str()]));
            assert_refused(&out, &[what]);
        }
    }
    assert_specials_kept(dir.path(), &specials);
    // With --force: the link itself is replaced (its target untouched); a FIFO or a device never.
    for (path, what) in &specials {
        let out = run(&mut profile(&scene, &["--json".as_ref(), path.as_os_str(), "--force".as_ref()]));
        if *what == "symbolic link" {
            assert!(out.status.success(), "{}", stderr(&out));
            assert!(std::fs::symlink_metadata(path).unwrap().is_file());
        } else {
            assert_refused(&out, &[what]);
        }
    }
    assert_eq!(std::fs::read(dir.path().join("target.txt")).unwrap(), b"keep", "written through the link");
}

#[test]
fn profile_side_outputs_keep_the_umask_and_leave_no_temporary() {
    let dir = tempfile::tempdir().unwrap();
    let scene = scene(dir.path());
    let out_dir = dir.path().join("out");
    std::fs::create_dir(&out_dir).unwrap();
    let (json, csv, trace) = (out_dir.join("p.json"), out_dir.join("p.csv"), out_dir.join("p.trace.json"));
    let mut c = Command::new("sh");
    c.arg("-c").arg("umask 022; exec \"$@\"").arg("sh").arg(env!("CARGO_BIN_EXE_illume"));
    c.env("ILLUME_VALIDATION", "1").env("ILLUME_PIPELINE_CACHE", "off");
    c.arg("profile").arg(&scene).args(["--width", "24", "--height", "16", "--frames", "1", "--warmup", "0"]);
    c.arg("--json").arg(&json).arg("--csv").arg(&csv).arg("--trace").arg(&trace);
    let out = run(&mut c);
    assert!(out.status.success(), "{}", stderr(&out));
    for path in [&json, &csv, &trace] {
        let mode = std::fs::metadata(path).unwrap().permissions().mode() & 0o777;
        assert_eq!(mode, 0o644, "{}: mode {mode:o} under umask 022", path.display());
    }
    let mut names: Vec<String> =
        std::fs::read_dir(&out_dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into()).collect();
    names.sort();
    assert_eq!(names, ["p.csv", "p.json", "p.trace.json"]);
}

#[test]
fn profile_refuses_one_file_for_two_outputs_and_a_missing_folder_before_loading() {
    let dir = tempfile::tempdir().unwrap();
    let scene = scene(dir.path());
    let same = dir.path().join("same.json");
    let out = run(&mut profile(&scene, &["--json".as_ref(), same.as_os_str(), "--trace".as_ref(), same.as_os_str()]));
    assert_refused(&out, &["two outputs"]);
    assert!(!same.exists());
    // A scene that does not load: the output's error comes first, so nothing was read.
    let garbage = dir.path().join("garbage.gltf");
    std::fs::write(&garbage, b"not a scene").unwrap();
    let missing = dir.path().join("no/such/folder/p.json");
    let out = run(&mut profile(&garbage, &["--json".as_ref(), missing.as_os_str()]));
    assert_refused(&out, &["does not exist", "no/such/folder"]);
}

/// A manifest of one job in `dir` writing `out/a.png`.
fn manifest(dir: &Path, scene: &Path) -> PathBuf {
    let path = dir.join("jobs.jsonl");
    let job = serde_json::json!({ "scene": scene, "output": "out/a.png", "width": 24, "height": 16 });
    std::fs::write(&path, job.to_string() + "\n").unwrap();
    path
}

fn batch(manifest: &Path, trace: &Path, force: bool) -> Command {
    let mut c = illume();
    c.arg("batch").arg(manifest).arg("--trace").arg(trace);
    if force {
        c.arg("--force");
    }
    c
}

#[test]
fn batch_trace_never_replaces_the_manifest_the_scene_or_the_batchs_images() {
    let dir = tempfile::tempdir().unwrap();
    let scene = scene(dir.path());
    let manifest = manifest(dir.path(), &scene);
    let (scene_bytes, manifest_bytes) = (std::fs::read(&scene).unwrap(), std::fs::read(&manifest).unwrap());
    let image = dir.path().join("out/a.png");
    for force in [false, true] {
        for (target, words) in
            [(&manifest, "never replaces its input"), (&scene, "never replaces its input"), (&image, "this run's output")]
        {
            let out = run(&mut batch(&manifest, target, force));
            assert_refused(&out, &[words]);
            assert_eq!(out.status.code(), Some(2), "a usage error: nothing rendered");
        }
    }
    assert_eq!(std::fs::read(&scene).unwrap(), scene_bytes);
    assert_eq!(std::fs::read(&manifest).unwrap(), manifest_bytes);
    assert!(!image.exists(), "an image was rendered although the trace was refused");
    // Once the image exists (a resumed run), the trace is refused as that file too.
    let out = run(illume().arg("batch").arg(&manifest));
    assert!(out.status.success(), "{}", stderr(&out));
    let png = std::fs::read(&image).unwrap();
    let out = run(&mut batch(&manifest, &image, true));
    assert_refused(&out, &["this run's output"]);
    assert_eq!(std::fs::read(&image).unwrap(), png);
}

#[test]
fn batch_trace_refuses_fifos_links_and_devices_before_rendering() {
    let dir = tempfile::tempdir().unwrap();
    let scene = scene(dir.path());
    let manifest = manifest(dir.path(), &scene);
    let specials = specials(dir.path());
    for (path, what) in &specials {
        let out = run(&mut batch(&manifest, path, false));
        assert_refused(&out, &[what]);
    }
    assert_specials_kept(dir.path(), &specials);
    assert!(!dir.path().join("out/a.png").exists(), "rendered although the trace was refused");
    // A trace in a folder the batch makes, as it makes its output folders.
    let trace = dir.path().join("traces/run.trace.json");
    let out = run(&mut batch(&manifest, &trace, false));
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(std::fs::read_to_string(&trace).unwrap().contains("traceEvents"));
}

#[test]
fn a_missing_output_folder_fails_before_the_scene_is_read() {
    let dir = tempfile::tempdir().unwrap();
    let garbage = dir.path().join("garbage.gltf");
    std::fs::write(&garbage, b"not a scene").unwrap();
    let out = run(illume().arg("render").arg(&garbage).arg("-o").arg(dir.path().join("no/such/a.png")));
    assert_refused(&out, &["does not exist", "no/such"]);
    // A batch creates its output folders; one it cannot create (a file in the way) is found before
    // expanding `camera: "all"` reads the scene.
    std::fs::write(dir.path().join("file"), b"").unwrap();
    let jobs = dir.path().join("jobs.jsonl");
    let job = serde_json::json!({ "scene": garbage, "output": "file/sub/{camera}.png", "camera": "all" });
    std::fs::write(&jobs, job.to_string()).unwrap();
    let out = run(illume().arg("batch").arg(&jobs));
    assert_refused(&out, &["cannot create the output folder"]);
    assert_eq!(out.status.code(), Some(2));
}

/// A folder where writes fail once a file passes `KIB` KiB: a tmpfs of that size where it may be
/// mounted (root with CAP_SYS_ADMIN: a real ENOSPC), else the same folder under a file-size limit
/// (`ulimit -f`, SIGXFSZ ignored: the write fails with EFBIG), so the test runs for any user.
struct FullDisk {
    dir: PathBuf,
    mounted: bool,
}

const KIB: u32 = 96;

impl FullDisk {
    fn new(dir: &Path) -> Self {
        std::fs::create_dir_all(dir).unwrap();
        let mounted = Command::new("mount")
            .args(["-t", "tmpfs", "-o", &format!("size={KIB}k"), "tmpfs"])
            .arg(dir)
            .stderr(std::process::Stdio::null())
            .status()
            .is_ok_and(|s| s.success());
        FullDisk { dir: dir.to_owned(), mounted }
    }

    /// `illume ARGS`, under the file-size limit where no tmpfs could be mounted.
    fn illume(&self) -> Command {
        if self.mounted {
            return illume();
        }
        let mut c = Command::new("sh");
        // POSIX `ulimit -f` counts 512-byte blocks.
        c.arg("-c").arg(format!(r#"trap "" XFSZ; ulimit -f {}; exec "$0" "$@""#, KIB * 2)).arg(env!("CARGO_BIN_EXE_illume"));
        c.env("ILLUME_VALIDATION", "1").env("ILLUME_PIPELINE_CACHE", "off");
        c
    }

    /// What the failed write says.
    fn error(&self) -> &'static str {
        if self.mounted {
            "No space left on device"
        } else {
            "File too large"
        }
    }
}

impl Drop for FullDisk {
    fn drop(&mut self) {
        if self.mounted {
            let _ = Command::new("umount").arg(&self.dir).status();
        }
    }
}

#[test]
fn a_job_whose_aov_write_hits_a_full_disk_leaves_none_of_its_files() {
    let dir = tempfile::tempdir().unwrap();
    let scene = scene(dir.path());
    // Room for the PNG (a few KiB at fast compression) but not for the AOV EXR (128² × 7 floats).
    let disk = FullDisk::new(&dir.path().join("disk"));
    let jobs = dir.path().join("jobs.jsonl");
    let job = |name: &str| {
        serde_json::json!({ "scene": scene, "output": disk.dir.join(name), "width": 128, "height": 96, "aov": ["depth", "normal", "position"] })
            .to_string()
    };
    std::fs::write(&jobs, job("new.png")).unwrap();
    let out = run(disk.illume().arg("batch").arg(&jobs));
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(1), "the job must fail: {err}");
    assert!(err.contains(disk.error()), "{err}");
    let left: Vec<_> = std::fs::read_dir(&disk.dir).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert!(left.is_empty(), "the failed job left {left:?}");
    // Replacing: what was there before the run stays as it was, also the PNG.
    std::fs::write(disk.dir.join("old.png"), b"previous image").unwrap();
    std::fs::write(&jobs, job("old.png")).unwrap();
    let out = run(disk.illume().arg("batch").arg(&jobs));
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    assert_eq!(std::fs::read(disk.dir.join("old.png")).unwrap(), b"previous image", "the failed job replaced the PNG");
    let left: Vec<_> = std::fs::read_dir(&disk.dir).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert_eq!(left, ["old.png"], "temporaries left");
}
