//! The batch manifest from text: parsed (every key checked, paths resolved against a folder) and
//! expanded into images (cameras "all", orbits, frames, output and AOV templates, duplicate
//! outputs). Every input must give jobs and images or a one-line error without ESC, never panic.
//! Nothing is written; relative paths resolve in fuzz/files/.
#![no_main]

use illume::batch::expand::expand;
use illume::batch::manifest::{parse, Cameras, Job, JobSpec, Times};
use libfuzzer_sys::fuzz_target;
use std::path::Path;

/// The fuzzing budget for one input's images: expansion allocates per image, so a manifest that
/// asks for more (an orbit of 10⁹ cameras) is counted here and not expanded.
const MAX_IMAGES: u128 = 100_000;

/// Cameras × times of `job`, counted without expanding it (`"all"`: the camera count given below).
fn images_of(job: &Job) -> u128 {
    let cameras = match &job.cameras {
        Cameras::All => 3,
        Cameras::Orbit(o) => u128::from(o.count),
        _ => 1,
    };
    let times = match &job.times {
        Times::Frames(f) => f.times().len() as u128,
        _ => 1,
    };
    cameras * times
}

fn one_line(message: &str) {
    assert!(!message.contains('\n') && !message.contains('\u{1b}'), "an error of more than one line or with ESC: {message:?}");
}

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let base = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/files"));
    match parse(text, &JobSpec::default(), base, "jobs.jsonl") {
        Err(e) => one_line(&e.to_string()),
        Ok(jobs) => {
            if jobs.iter().map(images_of).sum::<u128>() > MAX_IMAGES {
                return;
            }
            // A scene's camera count from its name, so that "all" meets 0 to 3 cameras.
            let cameras = |scene: &Path| Ok(scene.as_os_str().len() % 4);
            match expand(&jobs, cameras) {
                Err(e) => one_line(&e.to_string()),
                Ok(images) => assert!(images.iter().enumerate().all(|(i, im)| im.index == i && im.job < jobs.len())),
            }
        }
    }
});
