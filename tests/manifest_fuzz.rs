//! A short, fixed-seed fuzzing pass over the batch manifest: parsing (every key checked, paths
//! resolved) and expansion into images (the CI part; the coverage-guided runs are the `manifest`
//! target in `fuzz/`, see docs/robustness.md). Seeds: the example of docs/batch.md and manifests
//! that use every key, among them output paths with an escape sequence and a bidirectional
//! override. Each mutant must give images or fail with a one-line error in which no control or
//! bidirectional character is raw and no number runs to dozens of digits; a panic fails the test
//! and prints the seed and mutant number.
//!
//! `ILLUME_FUZZ_WRITE_SEEDS=DIR` also writes the seeds to DIR, which is how `fuzz/manifest_seeds/`
//! is made.

#[path = "common/mutation.rs"]
mod mutation;

use illume::batch::expand::{expand_with, ExpandOptions};
use illume::batch::manifest::{parse, JobSpec};
use illume::batch::shard::Shard;
use mutation::{mutate, Rng};
use std::path::Path;

/// The image cap for the mutants: lower than the batch's default so that each mutant expands in
/// milliseconds; a mutant asking for more (an orbit of 10⁹ cameras) meets the cap's error.
const MAX_IMAGES: usize = 100_000;

/// Manifests that reach every key and placeholder, one job per line.
fn seeds() -> Vec<(String, String)> {
    let doc = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/batch.md")).expect("docs/batch.md");
    let example: String = doc
        .split("```json\n")
        .nth(1)
        .and_then(|rest| rest.split("```").next())
        .expect("docs/batch.md has a ```json example")
        .into();
    let every_key = [
        r#"{"scene": "a.gltf", "output": "out/{scene}-{index}.png", "width": 64, "height": 48, "shading": "gouraud", "tolerance": 1.5, "specular": "blinn-phong", "gbuffer-position": "depth", "gbuffer_normal": "oct16", "culling": "in-pass", "specialize": false, "transfer": "srgb"}"#,
        r#"{"scene": "b.glb", "output": "out/b-{frame}.exr", "frames": {"start": 0.5, "end": 1.5, "fps": 4}, "animation": "0", "aov": ["depth", "normal", "albedo", "position", "mesh", "material", "coverage"]}"#,
        r#"{"scene": "b.glb", "output": "out/b-t.png", "time": 0.25, "animation": "walk", "aov": ["depth", "mesh"], "aov-output": "out/b-t-{aov}.exr"}"#,
        r#"{"scene": "sub/c.gltf", "output": "/tmp/illume-fuzz-never-written/c.png", "lights": "both", "light": ["directional,dir=0,-1,-1,intensity=3,color=1,1,1", "point,pos=0,2,0,intensity=10,range=8", "spot,pos=0,3,0,dir=0,-1,0,inner=0.2,outer=0.4"], "ambient": [0.1, 0.1, 0.1], "background": [0, 0, 0.2], "exposure": -1.5}"#,
        r#"{"scene": "c.gltf", "output": "out/c-{camera}.png", "orbit": {"count": 5}, "lights": "default", "culling": "off"}"#,
        r#"{"scene": "c.gltf", "output": "out/c-pose.png", "camera": {"eye": [1, 2, 3], "target": [0, 0, 0], "up": [0, 0, 1], "yfov": 1.2}, "gbuffer_position": "f32", "gbuffer-normal": "f16"}"#,
        r#"{"scene": "d.gltf", "output": "out/d-{camera}-{frame}.png", "camera": "all", "frames": {"start": 0, "end": 0.5, "fps": 4}}"#,
    ];
    let hostile = [
        "{\"scene\": \"e.gltf\", \"output\": \"out/\\u001b[2J\\u001b]0;x\\u0007-{camera}.png\", \"orbit\": {\"count\": 2}}",
        "{\"scene\": \"\\u202ef.gltf\", \"output\": \"out/\\u202egnp.png\", \"camera\": \"\\u001b[31mred\"}",
        "\u{feff}{\"scene\": \"g.gltf\", \"output\": \"out/g.png\", \"time\": 1e-300, \"exposure\": 1e-7}",
    ];
    vec![
        ("docs-example.jsonl".into(), example),
        ("every-key.jsonl".into(), every_key.join("\n") + "\n"),
        ("hostile-names.jsonl".into(), hostile.join("\n") + "\n"),
        ("one-line.jsonl".into(), every_key[0].to_string()),
    ]
}

/// A terminal-safe one-line message: no control or bidirectional character, no 40-digit number.
fn check_message(message: &str) -> Result<(), String> {
    let hidden =
        |c: char| c.is_control() || matches!(c, '\u{200e}' | '\u{200f}' | '\u{202a}'..='\u{202e}' | '\u{2066}'..='\u{2069}');
    if let Some(c) = message.chars().find(|&c| hidden(c)) {
        return Err(format!("raw {c:?}"));
    }
    let longest_number = message.split(|c: char| !c.is_ascii_digit()).map(str::len).max().unwrap_or(0);
    if longest_number >= 40 {
        return Err(format!("a number of {longest_number} digits"));
    }
    Ok(())
}

/// What one manifest text comes to: Ok(images) or the error's message, checked.
fn run(text: &str, base: &Path) -> Result<usize, String> {
    let jobs = parse(text, &JobSpec::default(), base, "jobs.jsonl").map_err(|e| e.to_string())?;
    // A shard from the text's length, so that shard selection is exercised too.
    let count = 1 + (text.len() % 3) as u32;
    let shard = Shard::parse(&format!("{}/{count}", text.len() as u32 % count)).expect("a valid shard");
    let options = ExpandOptions { max_images: MAX_IMAGES, shard, host_memory: None };
    // A scene's camera count from its name, so that "all" meets 0 to 3 cameras.
    let expansion = expand_with(&jobs, |scene| Ok(scene.as_os_str().len() % 4), &options).map_err(|e| e.to_string())?;
    let images = &expansion.images;
    assert!(images.iter().all(|im| shard.takes(im.index) && im.index < expansion.total && im.job < jobs.len()));
    assert!(images.windows(2).all(|w| w[0].index < w[1].index));
    Ok(images.len())
}

#[test]
fn mutated_manifests_never_panic() {
    let seeds = seeds();
    let base = tempfile::tempdir().expect("temp dir");
    if let Ok(dir) = std::env::var("ILLUME_FUZZ_WRITE_SEEDS") {
        std::fs::create_dir_all(&dir).expect("create the seed folder");
        for (name, text) in &seeds {
            std::fs::write(Path::new(&dir).join(name), text).expect("write a seed");
        }
    }
    // Every seed is a valid manifest: the mutants start from text that reaches every check.
    for (name, text) in &seeds {
        if let Err(e) = run(text, base.path()) {
            panic!("seed {name} does not expand: {e}");
        }
    }
    let mut rng = Rng(0x5555_6666_7777_8888);
    let (mut expanded, mut failed) = (0, 0);
    const MUTANTS_PER_SEED: usize = 1500;
    for (s, (name, text)) in seeds.iter().enumerate() {
        let other = seeds[(s + 1) % seeds.len()].1.as_bytes();
        for m in 0..MUTANTS_PER_SEED {
            let bytes = mutate(text.as_bytes(), other, &mut rng);
            // The batch reads its manifest as UTF-8 text.
            let mutant = String::from_utf8_lossy(&bytes);
            match std::panic::catch_unwind(|| run(&mutant, base.path())) {
                Ok(Ok(_)) => expanded += 1,
                Ok(Err(message)) => {
                    if let Err(why) = check_message(&message) {
                        panic!("seed {name}, mutant {m}: {why} in {message:?}");
                    }
                    failed += 1;
                }
                Err(_) => panic!("seed {name}, mutant {m} panicked (text: {mutant:?})"),
            }
        }
    }
    // Both outcomes occur: the mutants are neither all trivially broken nor all unchanged.
    eprintln!("{} mutants: {expanded} expanded, {failed} failed cleanly", expanded + failed);
    assert!(expanded > 0 && failed > 0, "{expanded} expanded, {failed} failed");
}
