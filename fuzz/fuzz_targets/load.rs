//! The glTF loader from bytes, and what a render does with the scene on the CPU before it needs a
//! device: every input must load or fail with a one-line error, never panic. Each input is loaded
//! at a time between keys (animations, skins and morph targets sampled; textures decoded), its
//! camera chosen and checked, its frame constants and (for small scenes) `--shading auto`'s choice
//! computed; then described as `illume inspect` does, at the rest pose. External files resolve in
//! fuzz/files/ (what the seeds in fuzz/seeds/ name), under the default path policy.
#![no_main]

use illume::camera::{orbit_camera, View};
use illume::options::{Shading, SpecularModel};
use illume::passes::FrameConstants;
use illume::scene::inspect::inspect_slice;
use illume::scene::{load_from_slice, LoadOptions, SceneTime};
use libfuzzer_sys::fuzz_target;
use std::path::Path;

fn one_line(message: &str) {
    assert!(!message.contains('\n') && !message.contains('\u{1b}'), "an error of more than one line or with ESC: {message:?}");
}

fuzz_target!(|data: &[u8]| {
    let folder = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/files"));
    let timed = LoadOptions { time: SceneTime { time: Some(0.4), ..SceneTime::default() }, ..LoadOptions::default() };
    match load_from_slice(data, folder, &timed) {
        Err(e) => one_line(&e.to_string()),
        Ok(scene) => {
            let camera = illume::choose_camera(&scene, None).expect("the default camera always exists");
            for camera in [camera, orbit_camera(&scene, 1, 8, 0.3)] {
                let view = View::new(&camera, 64, 48);
                if let Err(e) = view.check_range(&scene) {
                    one_line(&e.to_string());
                    continue;
                }
                let _ = FrameConstants::new(&scene, &view);
                if scene.triangle_count() <= 64 {
                    let _ =
                        illume::auto::choose(&scene, &scene.meshes, &view, SpecularModel::default(), Shading::DEFAULT_TOLERANCE);
                }
            }
            if let Some(warning) = illume::auto::unapplied_inputs(&scene, &Shading::Auto { tolerance: 2.0 }) {
                one_line(&warning);
            }
            // Warnings: no ESC (a two-line warning from a truncated JPEG is known and handled elsewhere).
            for warning in &scene.warnings {
                assert!(!warning.contains('\u{1b}'), "ESC in a warning: {warning:?}");
            }
        }
    }
    if let Err(e) = inspect_slice(data, folder, &LoadOptions::default()) {
        one_line(&e);
    }
});
