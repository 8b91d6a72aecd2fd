//! The batch manifest from text: parsed (every key checked, paths resolved against a folder) and
//! expanded into images (cameras "all", orbits, frames, output and AOV templates, duplicate
//! outputs). Every input must give jobs and images or a one-line error without ESC, never panic.
//! Nothing is written; relative paths resolve in fuzz/files/.
#![no_main]

use illume::batch::expand::{expand_with, ExpandOptions};
use illume::batch::manifest::{parse, JobSpec};
use illume::batch::shard::Shard;
use libfuzzer_sys::fuzz_target;
use std::path::Path;

/// The image cap for one input: lower than the batch's default so that each input expands in
/// milliseconds; an input asking for more (an orbit of 10⁹ cameras) meets the cap's error.
const MAX_IMAGES: usize = 100_000;

fn one_line(message: &str) {
    assert!(!message.contains('\n') && !message.contains('\u{1b}'), "an error of more than one line or with ESC: {message:?}");
}

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let base = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/files"));
    match parse(text, &JobSpec::default(), base, "jobs.jsonl") {
        Err(e) => one_line(&e.to_string()),
        Ok(jobs) => {
            // A shard from the input's length, so that shard selection is exercised too.
            let count = 1 + (data.len() % 3) as u32;
            let shard = Shard::parse(&format!("{}/{count}", data.len() as u32 % count)).expect("a valid shard");
            let options = ExpandOptions { max_images: MAX_IMAGES, shard, host_memory: None };
            // A scene's camera count from its name, so that "all" meets 0 to 3 cameras.
            let cameras = |scene: &Path| Ok(scene.as_os_str().len() % 4);
            match expand_with(&jobs, cameras, &options) {
                Err(e) => one_line(&e.to_string()),
                Ok(expansion) => assert!(expansion
                    .images
                    .iter()
                    .all(|im| shard.takes(im.index) && im.index < expansion.total && im.job < jobs.len())),
            }
        }
    }
});
