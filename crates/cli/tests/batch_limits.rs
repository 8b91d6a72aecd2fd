//! What a batch costs is bounded before it is paid: a manifest whose jobs expand into more images
//! than `--max-images` (default 1,000,000) is a one-line manifest error naming the job's line and
//! the count, before any image is made or any device is touched; `--max-images` raises the cap;
//! a shard of a large batch makes only its own images.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

fn illume() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_illume"));
    c.env("ILLUME_VALIDATION", "1").env("ILLUME_PIPELINE_CACHE", "off");
    c
}

fn scene() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/default.gltf")
}

fn manifest(dir: &Path, jobs: &[serde_json::Value]) -> PathBuf {
    let path = dir.join("jobs.jsonl");
    let lines: Vec<String> = jobs.iter().map(|j| j.to_string()).collect();
    std::fs::write(&path, lines.join("\n")).unwrap();
    path
}

#[test]
fn an_orbit_of_a_billion_views_is_a_manifest_error_naming_the_line_and_the_count() {
    let dir = tempfile::tempdir().unwrap();
    let small = serde_json::json!({ "scene": scene(), "output": "out/a.png", "width": 16, "height": 16 });
    let huge = serde_json::json!({ "scene": scene(), "output": "out/{camera}.png", "orbit": { "count": 1_000_000_000u32 } });
    let jobs = manifest(dir.path(), &[small, huge]);
    let start = Instant::now();
    let out = illume().arg("batch").arg(&jobs).output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    assert!(stderr.contains("jobs.jsonl line 2: the batch reaches 1000000001 images"), "{stderr}");
    assert!(stderr.contains("more than the limit of 1000000") && stderr.contains("--max-images"), "{stderr}");
    assert!(start.elapsed() < Duration::from_secs(20), "counting took {:?}", start.elapsed());
    assert!(!dir.path().join("out").exists(), "an output folder was made");
}

#[test]
fn max_images_raises_the_cap() {
    let dir = tempfile::tempdir().unwrap();
    let orbit =
        serde_json::json!({ "scene": scene(), "output": "out/{camera}.png", "orbit": { "count": 3 }, "width": 16, "height": 16 });
    let jobs = manifest(dir.path(), &[orbit]);
    let out = illume().arg("batch").arg(&jobs).args(["--max-images", "2"]).output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("line 1: the batch reaches 3 images at this job (3 of its own), more than the limit of 2"),
        "{stderr}"
    );
    let out = illume().arg("batch").arg(&jobs).args(["--max-images", "3"]).output().unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    assert_eq!(std::fs::read_dir(dir.path().join("out")).unwrap().count(), 3);
}

#[test]
fn a_shard_of_a_million_frames_makes_only_its_own_images() {
    let dir = tempfile::tempdir().unwrap();
    // 0 to 41666 s at 24 fps: 999,985 frames; shard 0 of 200,000 takes 5 of them.
    let frames = serde_json::json!({
        "scene": scene(), "output": "out/{frame}.png", "width": 16, "height": 16,
        "frames": { "start": 0, "end": 41666, "fps": 24 },
    });
    let jobs = manifest(dir.path(), &[frames]);
    let out = illume().arg("batch").arg(&jobs).args(["--shard", "0/200000", "--json"]).output().unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let first: serde_json::Value = serde_json::from_slice(out.stdout.split(|&b| b == b'\n').next().unwrap()).unwrap();
    assert_eq!((first["images"].as_u64(), first["all_images"].as_u64()), (Some(5), Some(999_985)), "{first}");
    let mut names: Vec<String> = std::fs::read_dir(dir.path().join("out"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(names, ["000000.png", "200000.png", "400000.png", "600000.png", "800000.png"]);
}

/// An image with AOVs whose estimated host memory (frame, layers, EXR encoding) is more than the
/// process may take fails alone with class memory, before its frame renders and with no file left:
/// here 4096² with all seven AOVs (about 4 GiB) under a 3 GB address-space limit.
#[test]
fn an_exr_with_aovs_larger_than_the_memory_left_fails_before_rendering() {
    let dir = tempfile::tempdir().unwrap();
    let aovs = ["depth", "normal", "position", "albedo", "material", "mesh", "coverage"];
    let big = serde_json::json!({ "scene": scene(), "output": "out/big.exr", "width": 4096, "height": 4096, "aov": aovs });
    let small = serde_json::json!({ "scene": scene(), "output": "out/small.exr", "width": 32, "height": 32, "aov": aovs });
    let jobs = manifest(dir.path(), &[big, small]);
    let start = Instant::now();
    let out = Command::new("sh")
        .arg("-c")
        .arg("ulimit -v 3000000 && exec \"$0\" batch \"$1\"")
        .arg(env!("CARGO_BIN_EXE_illume"))
        .arg(&jobs)
        .env("ILLUME_VALIDATION", "1")
        .env("ILLUME_PIPELINE_CACHE", "off")
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    let failed: Vec<&str> = stderr.lines().filter(|l| l.contains("error")).collect();
    assert_eq!(failed.len(), 1, "{stderr}");
    assert!(
        failed[0].contains("jobs.jsonl line 1: image ")
            && failed[0].contains("memory error: out of memory: a 4096×4096 image with 7 AOVs"),
        "{stderr}"
    );
    assert!(failed[0].contains("of host memory, more than the"), "{stderr}");
    assert!(stderr.contains("1 ok, 0 skipped, 1 failed"), "{stderr}");
    assert!(!dir.path().join("out/big.exr").exists());
    assert!(dir.path().join("out/small.exr").exists());
    assert!(start.elapsed() < Duration::from_secs(60), "{:?}", start.elapsed());
}

/// `--workers` beyond the hardware threads is capped at them, with a one-line note.
#[test]
fn workers_beyond_the_hardware_threads_are_capped_with_a_note() {
    let dir = tempfile::tempdir().unwrap();
    let job = serde_json::json!({ "scene": scene(), "output": "out/a.png", "width": 16, "height": 16 });
    let jobs = manifest(dir.path(), &[job]);
    let out = illume().arg("batch").arg(&jobs).args(["--workers", "100000"]).output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{stderr}");
    let cores = std::thread::available_parallelism().unwrap().get();
    let note = format!("illume: --workers 100000: {cores} encode-and-write threads, one per hardware thread");
    assert_eq!(stderr.lines().filter(|l| *l == note).count(), 1, "{stderr}");
}
