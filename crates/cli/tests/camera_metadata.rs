//! The camera metadata of each image (`"view"` in the JSON line, `NAME.json` with `camera-json`):
//! back-projecting the depth AOV through it lands on the position AOV.

use exr::prelude::{FlatSamples, ReadChannels, ReadLayers};
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::Command;

fn illume() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_illume"));
    c.env("ILLUME_VALIDATION", "1").env("ILLUME_PIPELINE_CACHE", "off");
    c
}

fn scene() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/default.gltf")
}

/// Every f32 channel of an EXR file, by "layer.channel".
fn channels(path: &Path) -> HashMap<String, Vec<f32>> {
    let image = exr::prelude::read()
        .no_deep_data()
        .largest_resolution_level()
        .all_channels()
        .all_layers()
        .all_attributes()
        .from_file(path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut out = HashMap::new();
    for l in &image.layer_data {
        let layer = l.attributes.layer_name.as_ref().map_or(String::new(), |n| n.to_string());
        for c in &l.channel_data.list {
            if let FlatSamples::F32(v) = &c.sample_data {
                out.insert(format!("{layer}.{}", c.name), v.clone());
            }
        }
    }
    out
}

/// The view in an EXR's header (`illume:view`, JSON text), as every part of the file has it.
fn header_view(path: &Path) -> serde_json::Value {
    let meta = exr::meta::MetaData::read_from_file(path, false).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let views: Vec<serde_json::Value> = meta
        .headers
        .iter()
        .map(|h| {
            // The reader files an attribute it does not know under the part's own attributes.
            let name = exr::meta::attribute::Text::from("illume:view");
            let value = h.shared_attributes.other.get(&name).or_else(|| h.own_attributes.other.get(&name));
            let Some(exr::meta::attribute::AttributeValue::Text(text)) = value else {
                panic!("no illume:view in a header: {value:?}")
            };
            serde_json::from_str(&text.to_string()).unwrap()
        })
        .collect();
    assert!(!views.is_empty() && views.iter().all(|v| *v == views[0]));
    views[0].clone()
}

fn matrix<const N: usize>(v: &serde_json::Value) -> [[f64; N]; N] {
    let mut m = [[0.0; N]; N];
    for (r, row) in m.iter_mut().enumerate() {
        for (c, x) in row.iter_mut().enumerate() {
            *x = v[r][c].as_f64().unwrap_or_else(|| panic!("not a {N}×{N} matrix: {v}"));
        }
    }
    m
}

#[test]
fn depth_back_projected_through_the_view_lands_on_the_position_aov() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let jobs = d.join("jobs.jsonl");
    // An orbit (a turned camera) and an image wider than high, so that K's fx = fy and cx ≠ cy count.
    let job = serde_json::json!({
        "scene": scene(), "output": "o-{camera}.exr", "orbit": {"count": 3, "elevation": 0.4},
        "width": 96, "height": 64, "aov": ["depth", "position"], "camera-json": true,
    });
    std::fs::write(&jobs, job.to_string()).unwrap();
    let out = illume().current_dir(d).arg("batch").arg(&jobs).arg("--json").output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{}\n{stdout}", String::from_utf8_lossy(&out.stderr));
    let lines: Vec<serde_json::Value> = stdout
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .filter(|v: &serde_json::Value| v.get("index").is_some())
        .collect();
    assert_eq!(lines.len(), 3, "{stdout}");
    let mut worst: f64 = 0.0;
    let mut covered = 0;
    for line in &lines {
        let view = &line["view"];
        let output = d.join(line["output"].as_str().unwrap());
        // The file beside the image is the same object as the line's.
        let file: serde_json::Value = serde_json::from_slice(&std::fs::read(output.with_extension("json")).unwrap()).unwrap();
        assert_eq!(&file, view);
        // The line names it among the image's files.
        let named = line["files"]["camera_json"].as_str().unwrap_or_else(|| panic!("no camera_json in {}", line["files"]));
        assert_eq!(d.join(named), output.with_extension("json"));
        // And the EXR's header.
        assert_eq!(&header_view(&output), view);
        let (w, h) = (view["width"].as_u64().unwrap() as usize, view["height"].as_u64().unwrap() as usize);
        assert_eq!((w, h), (96, 64));
        let k = matrix::<3>(&view["K"]);
        let m = matrix::<4>(&view["camera_to_world_cv"]);
        let eye = [m[0][3], m[1][3], m[2][3]];
        let layers = channels(&output);
        let depth = &layers["depth.Z"];
        let position = [&layers["position.X"], &layers["position.Y"], &layers["position.Z"]];
        for v in 0..h {
            for u in 0..w {
                let i = v * w + u;
                let z = f64::from(depth[i]);
                if !z.is_finite() {
                    continue;
                }
                covered += 1;
                // OpenCV: the ray through the pixel's centre, scaled to depth z along the axis.
                let c = [(u as f64 + 0.5 - k[0][2]) / k[0][0] * z, (v as f64 + 0.5 - k[1][2]) / k[1][1] * z, z];
                let p: Vec<f64> = (0..3).map(|r| m[r][0] * c[0] + m[r][1] * c[1] + m[r][2] * c[2] + m[r][3]).collect();
                let q: Vec<f64> = position.iter().map(|ch| f64::from(ch[i])).collect();
                let error = (0..3).map(|r| (p[r] - q[r]).powi(2)).sum::<f64>().sqrt();
                let scale = (0..3).map(|r| (q[r] - eye[r]).powi(2)).sum::<f64>().sqrt();
                worst = worst.max(error / scale);
            }
        }
    }
    println!("{covered} covered pixels; largest back-projection error relative to the distance from the eye: {worst:.2e}");
    assert!(covered > 3 * 96 * 64 / 10, "only {covered} pixels covered");
    assert!(worst < 1e-5, "back-projection misses the position AOV by {worst:.2e} of the distance");
}

#[test]
fn render_writes_the_same_view_as_the_batch_for_the_same_camera() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let out = illume()
        .current_dir(d)
        .arg("render")
        .arg(scene())
        .args(["-o", "r.png", "--width", "80", "--height", "60", "--camera-json"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let out = illume()
        .current_dir(d)
        .arg("batch")
        .arg(scene())
        .args(["-o", "b.png", "--width", "80", "--height", "60", "--camera-json", "--json"])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let line: serde_json::Value = serde_json::from_str(stdout.lines().find(|l| l.contains("\"status\"")).unwrap()).unwrap();
    let render: serde_json::Value = serde_json::from_slice(&std::fs::read(d.join("r.json")).unwrap()).unwrap();
    let batch: serde_json::Value = serde_json::from_slice(&std::fs::read(d.join("b.json")).unwrap()).unwrap();
    assert_eq!(render, batch);
    assert_eq!(line["view"], batch);
    // The default camera is a perspective one: K is 3×3 with cx, cy the image's centre.
    assert_eq!((batch["K"][0][2].as_f64(), batch["K"][1][2].as_f64()), (Some(40.0), Some(30.0)));
    // Resumed: the image and its JSON are complete, so it is skipped.
    let again = illume()
        .current_dir(d)
        .arg("batch")
        .arg(scene())
        .args(["-o", "b.png", "--width", "80", "--height", "60", "--camera-json", "--json", "--skip-existing"])
        .output()
        .unwrap();
    assert!(String::from_utf8_lossy(&again.stdout).contains("\"skipped\":1"), "{}", String::from_utf8_lossy(&again.stdout));
}

/// The views of a batch with seeded random poses, by image index.
fn random_views(d: &Path, extra: &[&str]) -> Vec<(u64, serde_json::Value)> {
    let jobs = d.join("random.jsonl");
    let job = serde_json::json!({
        "scene": scene(), "output": "r-{camera}.png", "width": 32, "height": 24,
        "camera": {"random": {"count": 6, "seed": 7, "radius": [2, 4], "elevation": [10, 60], "azimuth": [0, 360], "target_jitter": 0.1, "yfov": [30, 50]}},
    });
    std::fs::write(&jobs, job.to_string()).unwrap();
    let out = illume().current_dir(d).arg("batch").arg(&jobs).args(["--json", "--force"]).args(extra).output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{}\n{stdout}", String::from_utf8_lossy(&out.stderr));
    let mut views: Vec<(u64, serde_json::Value)> = stdout
        .lines()
        .map(|l| serde_json::from_str::<serde_json::Value>(l).unwrap())
        .filter(|v| v.get("status").is_some())
        .map(|v| (v["index"].as_u64().unwrap(), v["view"].clone()))
        .collect();
    views.sort_by_key(|v| v.0);
    views
}

#[test]
fn random_poses_are_the_same_across_runs_and_shards() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let whole = random_views(d, &[]);
    assert_eq!(whole.len(), 6);
    assert_eq!(random_views(d, &[]), whole, "a second run drew other poses");
    let mut sharded = random_views(d, &["--shard", "0/2"]);
    sharded.extend(random_views(d, &["--shard", "1/2"]));
    sharded.sort_by_key(|v| v.0);
    assert_eq!(sharded, whole, "the shards drew other poses");
    // Six different poses, each a perspective view with K.
    for (i, (_, v)) in whole.iter().enumerate() {
        assert!(v["K"].is_array(), "{v}");
        assert!(whole[..i].iter().all(|(_, w)| w["camera_to_world"] != v["camera_to_world"]));
    }
}
