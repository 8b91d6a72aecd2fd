//! A batch whose device is lost mid-run: the image being rendered fails with class `device`, the
//! run stops (no image after it is attempted), and every image written before is complete, with no
//! temporary file left beside them.

mod common;

use illume::batch::expand::expand;
use illume::batch::manifest::{parse, JobSpec};
use illume::batch::run::{run, ErrorClass, RunOptions, Status};
use illume::batch::shard::Shard;
use illume::vulkan::{FaultPlan, FaultTarget};
use std::path::Path;

#[test]
fn a_lost_device_stops_the_run_and_every_written_image_is_complete() {
    let dir = tempfile::tempdir().unwrap();
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/default.gltf");
    let line =
        serde_json::json!({ "scene": scene, "output": "out/{camera}.png", "orbit": { "count": 8 }, "width": 48, "height": 32 });
    let jobs = parse(&line.to_string(), &JobSpec::default(), dir.path(), "jobs").unwrap();
    let images = expand(&jobs, |_| Ok(0)).unwrap();
    std::fs::create_dir_all(dir.path().join("out")).unwrap();
    let ctx = common::gpu::context();
    let mut reports = Vec::new();
    // Once two images are done, the next submission loses the device (the report arrives on the
    // render thread, between frames).
    let summary = run(&ctx, &jobs, &images, Shard::WHOLE, &RunOptions::default(), &mut |r| {
        reports.push(r.clone());
        if reports.len() == 2 {
            ctx.inject_faults(Some(FaultPlan { target: FaultTarget::Submissions, skip: 0, fail: 1 }));
        }
    })
    .unwrap();
    assert!(summary.device_failed, "{summary:?}");
    assert!(summary.failed == 1 && summary.ok >= 2 && summary.ok < 8, "{summary:?}");
    let failed: Vec<_> = reports.iter().filter(|r| matches!(r.status, Status::Failed { .. })).collect();
    assert_eq!(failed.len(), 1);
    assert!(matches!(&failed[0].status, Status::Failed { class: ErrorClass::Device, .. }), "{:?}", failed[0].status);
    assert_eq!(reports.len(), summary.ok + 1, "no image after the device was lost was attempted");
    let mut names: Vec<String> = std::fs::read_dir(dir.path().join("out"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    let mut written: Vec<String> = reports
        .iter()
        .filter(|r| r.status == Status::Ok)
        .map(|r| r.output.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    written.sort();
    assert_eq!(names, written, "only the finished images, and no temporaries");
    assert!(names.iter().all(|n| illume::output::is_complete(&dir.path().join("out").join(n))));
}
