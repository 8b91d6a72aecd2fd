//! `illume batch` end to end, in processes as users run it: shards running side by side render every
//! image exactly once; a run killed with SIGKILL and restarted with `--skip-existing` ends with every
//! image present and complete and no temporary files; a malformed manifest renders nothing; exit
//! statuses are the documented ones.

use serde_json::Value;
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

fn illume() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_illume"));
    // Lavapipe, with validation: a batch that draws validation messages is a failing batch.
    c.env("ILLUME_VALIDATION", "1").env("ILLUME_PIPELINE_CACHE", "off");
    c
}

fn scene() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/default.gltf")
}

/// A manifest of `jobs` orbits of `views` views each, 64 × 48, into `dir/out/`.
fn manifest(dir: &Path, jobs: usize, views: u32) -> PathBuf {
    let lines: Vec<String> = (0..jobs)
        .map(|j| {
            serde_json::json!({
                "scene": scene(),
                "output": format!("out/{j}-{{camera}}.png"),
                "orbit": { "count": views, "elevation": 0.2 + 0.1 * j as f64 },
                "width": 64, "height": 48,
            })
            .to_string()
        })
        .collect();
    let path = dir.join("jobs.jsonl");
    std::fs::write(&path, lines.join("\n")).unwrap();
    path
}

/// The JSON lines of a run's standard output that report an image.
fn image_lines(stdout: &[u8]) -> Vec<Value> {
    String::from_utf8_lossy(stdout)
        .lines()
        .map(|l| serde_json::from_str::<Value>(l).unwrap())
        .filter(|v| v.get("index").is_some())
        .collect()
}

fn outputs(dir: &Path) -> (BTreeSet<String>, Vec<String>) {
    let mut images = BTreeSet::new();
    let mut others = Vec::new();
    for e in std::fs::read_dir(dir.join("out")).unwrap() {
        let name = e.unwrap().file_name().to_string_lossy().into_owned();
        if name.ends_with(".png") {
            images.insert(name);
        } else {
            others.push(name);
        }
    }
    (images, others)
}

fn assert_complete(dir: &Path, images: &BTreeSet<String>) {
    for name in images {
        let path = dir.join("out").join(name);
        assert!(illume::output::is_complete(&path), "{name} is not a complete PNG");
        let decoded = image::open(&path).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!((decoded.width(), decoded.height()), (64, 48), "{name}");
    }
}

#[test]
fn shards_side_by_side_render_every_image_exactly_once() {
    let dir = tempfile::tempdir().unwrap();
    let jobs = manifest(dir.path(), 3, 7);
    let children: Vec<_> = (0..3)
        .map(|k| {
            illume()
                .args(["batch", jobs.to_str().unwrap(), "--json", "--shard", &format!("{k}/3")])
                .stdout(Stdio::piped())
                .stderr(Stdio::piped())
                .spawn()
                .unwrap()
        })
        .collect();
    let mut seen = Vec::new();
    for (k, child) in children.into_iter().enumerate() {
        let out = child.wait_with_output().unwrap();
        assert_eq!(out.status.code(), Some(0), "shard {k}: {}", String::from_utf8_lossy(&out.stderr));
        let first: Value = serde_json::from_str(String::from_utf8_lossy(&out.stdout).lines().next().unwrap()).unwrap();
        assert_eq!(first["shard"]["index"], k, "the first line names the shard");
        for line in image_lines(&out.stdout) {
            assert_eq!(line["status"], "ok", "{line}");
            assert_eq!(line["index"].as_u64().unwrap() % 3, k as u64, "shard {k} rendered {line}");
            seen.push(line["index"].as_u64().unwrap());
        }
    }
    seen.sort();
    assert_eq!(seen, (0..21).collect::<Vec<u64>>(), "every image once, over the shards");
    let (images, others) = outputs(dir.path());
    assert_eq!(images.len(), 21);
    assert!(others.is_empty(), "{others:?}");
    assert_complete(dir.path(), &images);
}

#[test]
fn a_run_killed_and_resumed_with_skip_existing_ends_complete() {
    let dir = tempfile::tempdir().unwrap();
    let jobs = manifest(dir.path(), 2, 40);
    let mut child =
        illume().args(["batch", jobs.to_str().unwrap(), "--json"]).stdout(Stdio::null()).stderr(Stdio::null()).spawn().unwrap();
    // Kill it mid-run: once a few images are there, with more to come.
    let start = std::time::Instant::now();
    loop {
        let written = std::fs::read_dir(dir.path().join("out")).map(|d| d.count()).unwrap_or(0);
        if written >= 5 || start.elapsed().as_secs() > 120 {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    let (before, _) = outputs(dir.path());
    assert!(!before.is_empty() && before.len() < 80, "killed after {} images: the test needs a run killed midway", before.len());
    assert_complete(dir.path(), &before);

    let out = illume().args(["batch", jobs.to_str().unwrap(), "--json", "--skip-existing"]).output().unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let lines = image_lines(&out.stdout);
    let skipped = lines.iter().filter(|l| l["status"] == "skipped").count();
    assert_eq!(skipped, before.len(), "the images written before the kill are skipped");
    assert_eq!(lines.len(), 80);
    let (images, others) = outputs(dir.path());
    assert_eq!(images.len(), 80);
    assert!(others.is_empty(), "temporary files left beside the images: {others:?}");
    assert_complete(dir.path(), &images);
}

#[test]
fn a_malformed_manifest_renders_nothing_and_failing_jobs_fail_alone() {
    let dir = tempfile::tempdir().unwrap();
    let good = serde_json::json!({ "scene": scene(), "output": "out/good.png", "width": 64, "height": 48 }).to_string();
    std::fs::write(
        dir.path().join("bad.jsonl"),
        format!("{good}\n{{\"scene\": \"a.gltf\", \"output\": \"x.png\", \"widht\": 3}}\n"),
    )
    .unwrap();
    let out = illume().args(["batch", dir.path().join("bad.jsonl").to_str().unwrap()]).output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("line 2") && stderr.contains("widht"), "{stderr}");
    assert_eq!(stderr.trim().lines().count(), 1, "{stderr}");
    assert!(!dir.path().join("out").exists(), "nothing is written for a malformed manifest");

    let missing = serde_json::json!({ "scene": dir.path().join("missing.gltf"), "output": "out/missing.png" }).to_string();
    std::fs::write(dir.path().join("mixed.jsonl"), format!("{good}\n{missing}\n")).unwrap();
    let out = illume().args(["batch", dir.path().join("mixed.jsonl").to_str().unwrap(), "--json"]).output().unwrap();
    assert_eq!(out.status.code(), Some(1), "some jobs failed: {}", String::from_utf8_lossy(&out.stderr));
    // Reported as they finish, which is not the manifest's order: sorted by index.
    let mut lines = image_lines(&out.stdout);
    lines.sort_by_key(|l| l["index"].as_u64());
    assert_eq!(lines.iter().map(|l| l["status"].as_str().unwrap()).collect::<Vec<_>>(), ["ok", "failed"]);
    assert_eq!(lines[1]["error"]["class"], "scene");
    assert!(dir.path().join("out/good.png").exists());
}

#[test]
fn the_short_form_renders_each_scene_with_the_template() {
    let dir = tempfile::tempdir().unwrap();
    let template = dir.path().join("{scene}.png");
    let conventions = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/examples/conventions.gltf");
    let out = illume()
        .args([
            "batch",
            scene().to_str().unwrap(),
            conventions.to_str().unwrap(),
            "-o",
            template.to_str().unwrap(),
            "--width",
            "64",
            "--height",
            "48",
        ])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    for name in ["default.png", "conventions.png"] {
        assert!(illume::output::is_complete(&dir.path().join(name)), "{name}");
    }
}

#[test]
fn aovs_go_into_one_multi_layer_exr_or_one_file_each() {
    let dir = tempfile::tempdir().unwrap();
    let lines = [
        serde_json::json!({ "scene": scene(), "output": "out/a.exr", "aov": ["depth", "normal", "mesh", "coverage"],
                            "width": 48, "height": 32, "shading": "gouraud" }),
        serde_json::json!({ "scene": scene(), "output": "out/b.png", "aov": ["albedo", "material"],
                            "aov-output": "out/b-{aov}.exr", "width": 48, "height": 32 }),
        serde_json::json!({ "scene": scene(), "output": "out/c.png", "aov": ["position"], "width": 48, "height": 32 }),
    ];
    let jobs = dir.path().join("jobs.jsonl");
    std::fs::write(&jobs, lines.map(|l| l.to_string()).join("\n")).unwrap();
    let out = illume().arg("batch").arg(&jobs).arg("--json").output().unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let (pngs, others) = outputs(dir.path());
    assert_eq!(pngs, BTreeSet::from(["b.png".to_string(), "c.png".to_string()]));
    let others: BTreeSet<String> = others.into_iter().collect();
    let expected = ["a.exr", "b-albedo.exr", "b-material.exr", "c.aov.exr"].map(String::from);
    assert_eq!(others, BTreeSet::from(expected));
    let layers = |name: &str| {
        use exr::prelude::{ReadChannels, ReadLayers};
        let read = exr::prelude::read().no_deep_data().largest_resolution_level().all_channels().all_layers().all_attributes();
        let image = read.from_file(dir.path().join("out").join(name)).unwrap();
        image
            .layer_data
            .iter()
            .map(|l| {
                let channels: Vec<String> = l.channel_data.list.iter().map(|c| c.name.to_string()).collect();
                format!("{}:{}", l.attributes.layer_name.as_ref().unwrap(), channels.join(","))
            })
            .collect::<Vec<_>>()
    };
    assert_eq!(layers("a.exr"), ["beauty:B,G,R", "depth:Z", "normal:X,Y,Z", "mesh:id", "coverage:A"]);
    assert_eq!(layers("b-albedo.exr"), ["albedo:B,G,R"]);
    assert_eq!(layers("b-material.exr"), ["material:id"]);
    assert_eq!(layers("c.aov.exr"), ["position:X,Y,Z"]);
    // A bad AOV name is a manifest error naming its line and key; nothing renders.
    std::fs::write(&jobs, serde_json::json!({ "scene": scene(), "output": "out/d.exr", "aov": ["depht"] }).to_string()).unwrap();
    let out = illume().arg("batch").arg(&jobs).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("line 1") && err.contains("aov") && err.contains("depht"), "{err}");
    assert!(!dir.path().join("out/d.exr").exists());
}

#[test]
fn lights_ambient_and_exposure_are_per_job_options() {
    let dir = tempfile::tempdir().unwrap();
    let job = |output: &str, extra: Value| {
        let mut j = serde_json::json!({ "scene": scene(), "output": output, "width": 40, "height": 30 });
        j.as_object_mut().unwrap().extend(extra.as_object().unwrap().clone());
        j.to_string()
    };
    let lines = [
        job("out/plain.exr", serde_json::json!({})),
        job("out/bright.exr", serde_json::json!({ "exposure": 1.0 })),
        job("out/rig.exr", serde_json::json!({ "lights": "default", "ambient": [0.0, 0.0, 0.0] })),
        job("out/added.exr", serde_json::json!({ "light": ["directional,dir=0,-1,0,intensity=2"] })),
    ];
    let jobs = dir.path().join("jobs.jsonl");
    std::fs::write(&jobs, lines.join("\n")).unwrap();
    let out = illume().arg("batch").arg(&jobs).arg("--json").output().unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let read = |name: &str| image::open(dir.path().join("out").join(name)).unwrap().into_rgb32f().into_raw();
    let (plain, bright) = (read("plain.exr"), read("bright.exr"));
    assert!(plain.iter().any(|&v| v > 0.0));
    assert!(plain.iter().zip(&bright).all(|(a, b)| (2.0 * a).to_bits() == b.to_bits()), "exposure 1 doubles exactly");
    assert_ne!(read("rig.exr"), plain, "the default rig lights differently");
    assert!(read("added.exr").iter().zip(&plain).all(|(a, p)| a >= p) && read("added.exr") != plain, "an added light only adds");
    // A bad light is a manifest error naming its line and key.
    std::fs::write(&jobs, job("out/x.png", serde_json::json!({ "light": ["directional,dir=0,-1"] }))).unwrap();
    let out = illume().arg("batch").arg(&jobs).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("line 1") && err.contains("light"), "{err}");
}

/// A triangle whose node moves from x = −1 at 0 s to x = 1 at 1 s (LINEAR), written into `dir`.
fn moving_triangle(dir: &Path) -> PathBuf {
    let floats: [f32; 17] = [-0.5, -0.5, 0.0, 0.5, -0.5, 0.0, 0.0, 0.5, 0.0, 0.0, 1.0, -1.0, 0.0, 0.0, 1.0, 0.0, 0.0];
    let bytes: Vec<u8> = floats.iter().flat_map(|f| f.to_le_bytes()).collect();
    std::fs::write(dir.join("tri.bin"), &bytes).unwrap();
    let gltf = serde_json::json!({
        "asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}],
        "buffers": [{"uri": "tri.bin", "byteLength": 68}],
        "bufferViews": [{"buffer": 0, "byteLength": 36}, {"buffer": 0, "byteOffset": 36, "byteLength": 8}, {"buffer": 0, "byteOffset": 44, "byteLength": 24}],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [-0.5, -0.5, 0.0], "max": [0.5, 0.5, 0.0]},
            {"bufferView": 1, "componentType": 5126, "count": 2, "type": "SCALAR", "min": [0.0], "max": [1.0]},
            {"bufferView": 2, "componentType": 5126, "count": 2, "type": "VEC3"}
        ],
        "animations": [{"channels": [{"sampler": 0, "target": {"node": 0, "path": "translation"}}],
                        "samplers": [{"input": 1, "output": 2, "interpolation": "LINEAR"}]}]
    });
    let path = dir.join("moving.gltf");
    std::fs::write(&path, gltf.to_string()).unwrap();
    path
}

#[test]
fn frames_expand_into_one_image_per_frame_posed_at_its_time() {
    let dir = tempfile::tempdir().unwrap();
    let scene = moving_triangle(dir.path());
    let camera = serde_json::json!({ "eye": [0.0, 0.0, 4.0], "target": [0.0, 0.0, 0.0] });
    let lines = [
        serde_json::json!({ "scene": scene, "output": "out/f{frame}.exr", "camera": camera, "frames": {"start": 0.0, "end": 1.0, "fps": 2.0}, "width": 48, "height": 32 }),
        serde_json::json!({ "scene": scene, "output": "out/half.exr", "camera": camera, "time": 0.5, "width": 48, "height": 32 }),
        serde_json::json!({ "scene": scene, "output": "out/rest.exr", "camera": camera, "width": 48, "height": 32 }),
    ];
    let jobs = dir.path().join("jobs.jsonl");
    std::fs::write(&jobs, lines.map(|l| l.to_string()).join("\n")).unwrap();
    let out = illume().arg("batch").arg(&jobs).arg("--json").output().unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let frames: Vec<(u64, f64)> = image_lines(&out.stdout)
        .iter()
        .filter(|v| v["output"].as_str().unwrap().contains("/f"))
        .map(|v| (v["frame"].as_u64().unwrap(), v["time"].as_f64().unwrap()))
        .collect();
    let mut sorted = frames.clone();
    sorted.sort_by_key(|f| f.0);
    assert_eq!(sorted, [(0, 0.0), (1, 0.5), (2, 1.0)]);
    let read = |name: &str| image::open(dir.path().join("out").join(name)).unwrap().into_rgb32f().into_raw();
    // The triangle's centroid column moves left to right: −1, 0, +1 in x at 0, ½, 1 s.
    let centroid = |img: &[f32]| {
        let (mut sum, mut n) = (0.0, 0.0);
        for (i, px) in img.chunks_exact(3).enumerate() {
            if px.iter().any(|&c| c > 0.0) {
                sum += (i % 48) as f64;
                n += 1.0;
            }
        }
        assert!(n > 0.0, "nothing drawn");
        sum / n
    };
    let (f0, f1, f2) = (read("f0.exr"), read("f1.exr"), read("f2.exr"));
    let (c0, c1, c2) = (centroid(&f0), centroid(&f1), centroid(&f2));
    assert!(c0 < c1 - 3.0 && c1 < c2 - 3.0, "centroids {c0} {c1} {c2}");
    assert!((c1 - 23.5).abs() < 1.0, "at ½ s the triangle is centred: {c1}");
    assert_eq!(f1, read("half.exr"), "frame 1 of 0..1 s at 2 fps is the time 0.5 image");
    assert_ne!(read("rest.exr"), f0, "without a time the rest pose (x = 0 here is not the first key)");
    assert_eq!(centroid(&read("rest.exr")), c1, "the rest pose has the node at the origin, as at ½ s");
}

#[test]
fn a_trace_has_the_render_thread_gpu_and_worker_rows_for_every_image() {
    let dir = tempfile::tempdir().unwrap();
    let jobs = manifest(dir.path(), 1, 4);
    let trace = dir.path().join("run.trace.json");
    // Per-pass GPU rows need timestamps: the device as it is, whatever ILLUME_DEVICE_PROFILE says.
    let out = illume().env_remove("ILLUME_DEVICE_PROFILE").arg("batch").arg(&jobs).arg("--trace").arg(&trace).output().unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let t: Value = serde_json::from_str(&std::fs::read_to_string(&trace).unwrap()).unwrap();
    let events = t["traceEvents"].as_array().unwrap();
    let row = |name: &str| {
        let meta = events.iter().find(|e| e["ph"] == "M" && e["args"]["name"].as_str().is_some_and(|n| n.starts_with(name)));
        meta.unwrap_or_else(|| panic!("no row {name}"))["tid"].as_u64().unwrap()
    };
    let (host, gpu, worker) = (row("host"), row("GPU"), row("worker 0"));
    let on = |tid: u64, prefix: &str| {
        events.iter().filter(|e| e["ph"] == "X" && e["tid"] == tid && e["name"].as_str().unwrap().starts_with(prefix)).count()
    };
    assert_eq!(on(host, "image "), 4, "one frame span per image on the render thread's row");
    assert!(on(host, "submit+wait") >= 4 && on(gpu, "lighting") >= 4, "host phases and GPU passes per frame");
    let encoded = events.iter().filter(|e| e["ph"] == "X" && e["name"].as_str().unwrap().starts_with("encode ")).count();
    assert_eq!(encoded, 4, "every image encoded on a worker row");
    assert!(on(worker, "encode ") + on(row("worker 1"), "encode ") == 4);
    assert!(events.iter().all(|e| e["ph"] != "X" || (e["ts"].as_f64().unwrap() >= 0.0 && e["dur"].as_f64().unwrap() >= 0.0)));
}

#[test]
fn what_is_drawn_differently_from_the_file_is_said_once_per_scene() {
    let dir = tempfile::tempdir().unwrap();
    // The textured example with its first image missing: a loader warning; flat shading: another.
    let textured = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/examples/textured.gltf");
    let mut doc: Value = serde_json::from_str(&std::fs::read_to_string(textured).unwrap()).unwrap();
    doc["images"][0]["uri"] = "missing.png".into();
    std::fs::write(dir.path().join("scene.gltf"), doc.to_string()).unwrap();
    let job = serde_json::json!({ "scene": dir.path().join("scene.gltf"), "output": "out/{camera}.png",
        "orbit": { "count": 3, "elevation": 0.3 }, "width": 64, "height": 48, "shading": "flat" });
    std::fs::write(dir.path().join("jobs.jsonl"), format!("{job}\n")).unwrap();
    let out = illume().args(["batch", dir.path().join("jobs.jsonl").to_str().unwrap()]).output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{stderr}");
    let warnings: Vec<&str> = stderr.lines().filter(|l| l.contains(": warning: ")).collect();
    assert_eq!(warnings.len(), 2, "one line each, not one per image: {stderr}");
    assert!(warnings[0].contains("missing.png") && warnings[0].contains("the material's factors are used"), "{stderr}");
    assert!(warnings[1].contains("drawn with flat shading"), "{stderr}");
}

#[test]
fn no_output_replaces_the_manifest_even_with_force() {
    let dir = tempfile::tempdir().unwrap();
    // Manifests whose own names are an image's and an AOV file's, with a job writing there.
    let image = serde_json::json!({"scene": scene(), "output": "jobs.png", "width": 32, "height": 24});
    let aov = serde_json::json!({"scene": scene(), "output": "ok.png", "aov": ["depth"], "aov-output": "jobs.exr", "width": 32, "height": 24});
    for (name, job) in [("jobs.png", image), ("jobs.exr", aov)] {
        let path = dir.path().join(name);
        let text = format!("{job}\n");
        std::fs::write(&path, &text).unwrap();
        for force in [false, true] {
            let mut c = illume();
            c.arg("batch").arg(&path).arg("--json");
            if force {
                c.arg("--force");
            }
            let out = c.output().unwrap();
            assert_eq!(out.status.code(), Some(1), "{name}: a job writing over its manifest did not fail alone");
            assert_eq!(std::fs::read_to_string(&path).unwrap(), text, "{name}: the manifest was replaced (force {force})");
            let stdout = String::from_utf8_lossy(&out.stdout);
            assert!(stdout.contains("illume never replaces its input"), "{stdout}");
        }
    }
}

#[test]
fn an_absurd_worker_count_runs_on_the_threads_the_machine_has() {
    let dir = tempfile::tempdir().unwrap();
    let jobs = manifest(dir.path(), 1, 2);
    let out = illume().arg("batch").arg(&jobs).arg("--workers").arg("100000").arg("--json").output().unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(String::from_utf8_lossy(&out.stdout).contains("\"ok\":2"), "{}", String::from_utf8_lossy(&out.stdout));
}

#[test]
fn a_bad_device_profile_is_a_usage_error_before_anything_renders() {
    let dir = tempfile::tempdir().unwrap();
    let jobs = manifest(dir.path(), 1, 1);
    let profile = dir.path().join("bad.json");
    std::fs::write(&profile, "{\"capabilities\":").unwrap();
    let out = illume().arg("batch").arg(&jobs).arg("--device-profile").arg(&profile).output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    assert!(stderr.contains("device profile") && stderr.contains("not valid JSON"), "{stderr}");
    assert!(!dir.path().join("out").exists(), "output folders made for a run that cannot start");
}
