//! Images with AOVs under a host-memory budget that holds one of them but not one beside a finished
//! frame still waiting for its worker: each image's frame renders only after every earlier image's
//! files are written, so the frames never add up past the budget.

mod common;

use illume::aov::{self, Aov};
use illume::batch::expand::expand;
use illume::batch::manifest::{parse, JobSpec};
use illume::batch::run::{run, RunOptions, Status};
use illume::batch::shard::Shard;
use illume::options::Named;
use std::path::Path;

#[test]
fn a_frame_that_fits_only_alone_waits_for_the_frames_still_being_written() {
    let dir = tempfile::tempdir().unwrap();
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/default.gltf");
    let (width, height) = (256, 192);
    let all: Vec<&str> = Aov::ALL.iter().map(|a| a.name()).collect();
    let line = serde_json::json!({ "scene": scene, "output": "out/{camera}.exr", "orbit": { "count": 6 },
        "width": width, "height": height, "aov": all });
    let jobs = parse(&line.to_string(), &JobSpec::default(), dir.path(), "jobs").unwrap();
    let images = expand(&jobs, |_| Ok(0)).unwrap();
    std::fs::create_dir_all(dir.path().join("out")).unwrap();
    let ctx = common::gpu::context();
    let (alone, held) = (aov::host_bytes(width, height, Aov::ALL), aov::held_bytes(width, height, Aov::ALL));
    assert!(held > 0 && held <= alone, "{held} {alone}");
    let options = RunOptions { workers: 2, host_memory: Some(alone + held / 2), ..RunOptions::default() };
    let mut reports = Vec::new();
    let summary = run(&ctx, &jobs, &images, Shard::WHOLE, &options, &mut |r| reports.push(r.clone())).unwrap();
    assert_eq!((summary.ok, summary.failed), (6, 0), "{summary:?}");
    reports.sort_by_key(|r| r.index);
    for (k, r) in reports.iter().enumerate() {
        assert!(matches!(r.status, Status::Ok), "{:?}", r.status);
        let start = r.ms.spans.frames.first().expect("a rendered image has a frame").start;
        for earlier in &reports[..k] {
            let written = earlier.ms.spans.write.iter().map(|w| w.2).max().expect("a written image has a write");
            assert!(start >= written, "image {}'s frame began before image {}'s files were written", r.index, earlier.index);
        }
    }
    common::gpu::assert_clean(&ctx, "a batch under a host-memory budget");
}
