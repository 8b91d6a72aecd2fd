//! A short, fixed-seed fuzzing pass over the glTF loader from bytes (the CI part of the fuzzing;
//! the long, coverage-guided runs are `fuzz/`, see docs/robustness.md). Seeds: small scenes written
//! with the tests' glTF writer, in every container, and the shipped example. Each mutant must load or
//! fail with a one-line error; a panic fails the test and prints the seed and mutant number.
//!
//! `ILLUME_FUZZ_WRITE_SEEDS=DIR` also writes the seeds (and the external buffer they name) to DIR,
//! which is how `fuzz/corpus/load/` is made.

#[path = "common/gltf_writer.rs"]
mod gltf_writer;

use gltf_writer::{Container, GltfWriter, U16, U8};
use illume::scene::{load_from_slice, LoadOptions};
use serde_json::json;
use std::f64::consts::FRAC_1_SQRT_2 as S;
use std::path::Path;

/// Named files: (file name, bytes).
type Files = Vec<(String, Vec<u8>)>;

/// Scenes that reach every part of the loader: meshes with and without normals and indices, every
/// index type and primitive mode, hierarchies, every light kind and extras convention, cameras,
/// materials with PBR data, KHR_materials_specular and extras.
fn writers() -> Vec<GltfWriter> {
    let tri = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
    let quad = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0]];
    let up = [[0.0, 0.0, 1.0]; 4];
    let mut out = Vec::new();

    let mut w = GltfWriter::new();
    let prim = w.primitive(&tri, Some(&up[..3]), Some(&[0, 1, 2]));
    let mesh = w.mesh(vec![prim]);
    w.root(json!({"mesh": mesh, "translation": [0, 0, -2]}));
    out.push(w);

    let mut w = GltfWriter::new();
    let mut strip = w.primitive(&quad, Some(&up), None);
    strip["mode"] = json!(5);
    let mut fan = w.primitive(&quad, None, None);
    fan["mode"] = json!(6);
    fan["indices"] = json!(w.indices(&[0, 1, 2, 3], U8));
    let mut list = w.primitive(&quad, None, None);
    list["indices"] = json!(w.indices(&[0, 1, 2, 0, 2, 3], U16));
    list["material"] = json!(0);
    let mesh = w.mesh(vec![strip, fan, list]);
    w.push(
        "materials",
        json!({"name": "M", "doubleSided": true, "pbrMetallicRoughness": {"baseColorFactor": [0.5, 0.4, 0.3, 1], "roughnessFactor": 0.3},
        "extensions": {"KHR_materials_specular": {"specularFactor": 0.5, "specularColorFactor": [1, 1, 0.5]}},
        "extras": {"ka": [0.1, 0.1, 0.1], "kd": [0.5, 0.5, 0.5], "ks": [0.2, 0.2, 0.2], "shininess": 40}}),
    );
    w.json["extensionsUsed"] = json!(["KHR_materials_specular"]);
    let child = w.node(json!({"mesh": mesh, "scale": [2, -1, 1], "rotation": [0, S, 0, S]}));
    w.root(json!({"matrix": [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 1, 2, 3, 1], "children": [child]}));
    out.push(w);

    let mut w = GltfWriter::new();
    let prim = w.primitive(&quad, Some(&up), Some(&[0, 1, 2, 0, 2, 3]));
    let mesh = w.mesh(vec![prim]);
    w.root(json!({"mesh": mesh, "name": "Ground"}));
    let ext = |i: usize| json!({"KHR_lights_punctual": {"light": i}});
    let lights = [
        json!({"type": "point", "color": [1, 0.5, 0.25], "intensity": 2, "extras": {"attenuation": [1, 0, 0.02]}}),
        json!({"type": "spot", "range": 10, "spot": {"innerConeAngle": 0.1, "outerConeAngle": 0.4}}),
        json!({"type": "spot", "spot": {"outerConeAngle": 0.5}, "extras": {"spotExponent": 20}}),
        json!({"type": "directional", "name": "Sun", "intensity": 0.3}),
    ];
    for l in lights {
        let i = w.light(l);
        w.root(json!({"translation": [0, 1, 2], "rotation": [-S, 0, 0, S], "extensions": ext(i)}));
    }
    w.push("cameras", json!({"type": "perspective", "perspective": {"yfov": 0.8, "znear": 0.1, "zfar": 100}}));
    w.push("cameras", json!({"type": "orthographic", "orthographic": {"xmag": 2, "ymag": 2, "znear": 0, "zfar": 50}}));
    w.root(json!({"camera": 0, "name": "Eye", "translation": [0, 0, 5]}));
    w.root(json!({"camera": 1, "translation": [0, 0, 3]}));
    w.json["scenes"][0]["extras"] = json!({"ambient": [0.05, 0.05, 0.05], "background": [0.1, 0.1, 0.2]});
    out.push(w);
    out
}

/// Every seed: (file name, bytes); and the external buffers the `External` seeds name (name, bytes),
/// which the fuzz folder holds.
pub fn seeds() -> (Files, Files) {
    let dir = tempfile::tempdir().expect("temp dir");
    let (mut seeds, mut bins) = (Vec::new(), Vec::new());
    for (i, w) in writers().iter().enumerate() {
        for (container, ext) in [(Container::Embedded, "gltf"), (Container::External, "gltf"), (Container::Glb, "glb")] {
            let stem = format!("seed{i}-{container:?}").to_lowercase();
            let path = w.write(dir.path(), &stem, container);
            seeds.push((format!("{stem}.{ext}"), std::fs::read(&path).expect("read seed")));
            if let Container::External = container {
                bins.push((format!("{stem}.bin"), w.bin.clone()));
            }
        }
    }
    let example = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/examples/conventions.gltf");
    seeds.push(("conventions.gltf".into(), std::fs::read(example).expect("read the example")));
    (seeds, bins)
}

/// xorshift64*: a deterministic stream, so a failure is reproducible from its numbers.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

/// Values that break assumptions: sizes at and past type limits, negatives, floats that overflow f32.
const INTERESTING: [&str; 16] = [
    "0",
    "-1",
    "1",
    "3",
    "255",
    "65536",
    "4294967295",
    "4294967296",
    "18446744073709551615",
    "1e39",
    "-1e39",
    "1e-45",
    "0.5",
    "[]",
    "{}",
    "\"\\u001b[2J\"",
];

/// One mutation of `input`: byte-level (flip, insert, delete, duplicate a span) or textual (a
/// number replaced by an interesting value, a span of another seed spliced in).
fn mutate(input: &[u8], other: &[u8], rng: &mut Rng) -> Vec<u8> {
    let mut out = input.to_vec();
    for _ in 0..1 + rng.below(4) {
        let len = out.len();
        match rng.below(6) {
            0 if len > 0 => {
                let i = rng.below(len);
                out[i] ^= 1 << rng.below(8);
            }
            1 => {
                let i = rng.below(len + 1);
                out.insert(i, rng.next() as u8);
            }
            2 if len > 1 => {
                let i = rng.below(len);
                let n = 1 + rng.below((len - i).min(64));
                out.drain(i..i + n);
            }
            3 if len > 1 => {
                let i = rng.below(len);
                let n = 1 + rng.below((len - i).min(64));
                let span = out[i..i + n].to_vec();
                let at = rng.below(len + 1);
                out.splice(at..at, span);
            }
            4 => {
                // Replace the digits of a number that starts at or after a random point.
                let from = rng.below(len + 1);
                if let Some(start) = out[from..].iter().position(u8::is_ascii_digit).map(|p| p + from) {
                    let end = out[start..]
                        .iter()
                        .position(|b| !(b.is_ascii_digit() || b".eE+-".contains(b)))
                        .map_or(len, |p| p + start);
                    let value = INTERESTING[rng.below(INTERESTING.len())].as_bytes();
                    out.splice(start..end, value.iter().copied());
                }
            }
            _ if !other.is_empty() => {
                let i = rng.below(other.len());
                let n = 1 + rng.below((other.len() - i).min(256));
                let at = rng.below(len + 1);
                out.splice(at..at, other[i..i + n].iter().copied());
            }
            _ => {}
        }
    }
    out
}

#[test]
fn mutated_scenes_never_panic() {
    let (seeds, bins) = seeds();
    let folder = tempfile::tempdir().expect("temp dir");
    for (name, bytes) in &bins {
        std::fs::write(folder.path().join(name), bytes).expect("write an external buffer");
    }
    if let Ok(dir) = std::env::var("ILLUME_FUZZ_WRITE_SEEDS") {
        let dir = Path::new(&dir);
        std::fs::create_dir_all(dir.join("files")).expect("create the seed folder");
        for (name, bytes) in &seeds {
            std::fs::write(dir.join(name), bytes).expect("write a seed");
        }
        for (name, bytes) in &bins {
            std::fs::write(dir.join("files").join(name), bytes).expect("write an external buffer");
        }
    }
    let options = LoadOptions::default();
    // Every seed is a valid scene: the mutants start from files that reach the whole loader.
    for (name, bytes) in &seeds {
        if let Err(e) = load_from_slice(bytes, folder.path(), &options) {
            panic!("seed {name} does not load: {e}");
        }
    }
    let mut rng = Rng(0x1111_2222_3333_4444);
    let (mut loaded, mut failed) = (0, 0);
    const MUTANTS_PER_SEED: usize = 3000;
    for (s, (name, bytes)) in seeds.iter().enumerate() {
        let other = &seeds[(s + 1) % seeds.len()].1;
        for m in 0..MUTANTS_PER_SEED {
            let mutant = mutate(bytes, other, &mut rng);
            let result = std::panic::catch_unwind(|| load_from_slice(&mutant, folder.path(), &options));
            match result {
                Ok(Ok(_)) => loaded += 1,
                Ok(Err(e)) => {
                    let message = e.to_string();
                    assert!(!message.contains('\n'), "seed {name}, mutant {m}: error not one line: {message:?}");
                    assert!(!message.contains('\u{1b}'), "seed {name}, mutant {m}: raw ESC in {message:?}");
                    failed += 1;
                }
                Err(_) => panic!("seed {name}, mutant {m} panicked (bytes: {:?})", String::from_utf8_lossy(&mutant)),
            }
        }
    }
    // Both outcomes occur: the mutants are neither all trivially broken nor all unchanged.
    eprintln!("{} mutants: {loaded} loaded, {failed} failed cleanly", loaded + failed);
    assert!(loaded > 0 && failed > 0, "{loaded} loaded, {failed} failed");
}
