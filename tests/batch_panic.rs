//! A panic while one image of a batch renders (a bug's stand-in: an injected panic before a
//! submission) fails that image with class `internal`, and the run goes on to render the rest.

mod common;

use illume::batch::expand::expand;
use illume::batch::manifest::{parse, JobSpec};
use illume::batch::run::{run, ErrorClass, RunOptions, Status};
use illume::batch::shard::Shard;
use illume::vulkan::{FaultPlan, FaultTarget};
use std::path::Path;

#[test]
fn a_panic_in_one_image_fails_that_image_and_the_run_goes_on() {
    let dir = tempfile::tempdir().unwrap();
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/default.gltf");
    let line =
        serde_json::json!({ "scene": scene, "output": "out/{camera}.png", "orbit": { "count": 6 }, "width": 48, "height": 32 });
    let jobs = parse(&line.to_string(), &JobSpec::default(), dir.path(), "jobs").unwrap();
    let images = expand(&jobs, |_| Ok(0)).unwrap();
    std::fs::create_dir_all(dir.path().join("out")).unwrap();
    let ctx = common::gpu::context();
    let mut reports = Vec::new();
    // Once two images are done, the next submission panics.
    let summary = run(&ctx, &jobs, &images, Shard::WHOLE, &RunOptions::default(), &mut |r| {
        reports.push(r.clone());
        if reports.len() == 2 {
            ctx.inject_faults(Some(FaultPlan { target: FaultTarget::Panics, skip: 0, fail: 1 }));
        }
    })
    .unwrap();
    assert!(!summary.device_failed, "{summary:?}");
    assert_eq!((summary.ok, summary.failed), (5, 1), "{summary:?}");
    let failed: Vec<_> = reports.iter().filter(|r| matches!(r.status, Status::Failed { .. })).collect();
    let Status::Failed { class, message } = &failed[0].status else { unreachable!() };
    assert_eq!(*class, ErrorClass::Internal);
    assert!(message.contains("injected panic") && !message.contains('\n'), "{message}");
    assert!(!dir.path().join("out").join(format!("{}.png", failed[0].camera)).exists(), "the failed image left a file");
    let mut names: Vec<String> = std::fs::read_dir(dir.path().join("out"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(names.len(), 5, "{names:?}");
    assert!(names.iter().all(|n| n.ends_with(".png")), "a temporary was left: {names:?}");
    common::gpu::assert_clean(&ctx, "a batch with a panicking image");
}
