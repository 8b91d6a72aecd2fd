//! A short, fixed-seed fuzzing pass over the glTF loader from bytes (the CI part of the fuzzing;
//! the long, coverage-guided runs are `fuzz/`, see docs/robustness.md). Seeds: small scenes written
//! with the tests' glTF writer, in every container (among them PNG and JPEG textures as data URI,
//! buffer view and external file; animations of every path and interpolation, a skin, morph
//! targets), the shipped example, and inputs the coverage-guided runs found (`fuzz/regressions/`).
//! Each mutant must load or fail with a one-line error; a panic fails the test and prints the seed
//! and mutant number.
//!
//! `ILLUME_FUZZ_WRITE_SEEDS=DIR` also writes the seeds to DIR and the external files they name to
//! DIR/files, which is how `fuzz/seeds/` and `fuzz/files/` are made.

#[path = "common/gltf_writer.rs"]
mod gltf_writer;
#[path = "common/mutation.rs"]
mod mutation;

use gltf_writer::{encode, png, Container, GltfWriter, FLOAT, U16, U8};
use illume::scene::{load_from_slice, LoadOptions, SceneTime};
use mutation::{mutate, Rng};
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

    out.push(textured());
    out.push(animated());
    out
}

/// The external image the textured seed names (in the scene's folder, as fuzz/files/ holds it).
const EXTERNAL_IMAGE: &str = "texture-64.png";

/// A 64×64 RGBA gradient, PNG: the textured seed's external image.
fn external_image() -> Vec<u8> {
    let rgba: Vec<u8> = (0..64 * 64).flat_map(|i| [(i % 64 * 4) as u8, (i / 64 * 4) as u8, 128, 255]).collect();
    png(64, 64, &rgba)
}

/// Textures of every kind the loader decodes: a PNG data URI (base colour, MASK), a JPEG in a
/// buffer view (emissive, KHR_texture_transform, TEXCOORD_1), an external PNG (normal map, with
/// TANGENT), samplers, COLOR_0, and a BLEND material.
fn textured() -> GltfWriter {
    let quad = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0]];
    let mut w = GltfWriter::new();
    let checker: Vec<u8> =
        (0..8 * 8).flat_map(|i| if (i % 8 + i / 8) % 2 == 0 { [255, 255, 255, 255] } else { [0, 0, 0, 128] }).collect();
    let data_uri = w.image_data_uri(&png(8, 8, &checker), "image/png");
    let jpeg = encode(
        image::DynamicImage::ImageRgb8(image::RgbImage::from_fn(16, 16, |x, y| image::Rgb([(x * 16) as u8, (y * 16) as u8, 60]))),
        image::ImageFormat::Jpeg,
    );
    let in_view = w.image_in_view(&jpeg, "image/jpeg");
    let external = w.push("images", json!({"uri": EXTERNAL_IMAGE, "name": "normals"}));
    let base = w.texture(data_uri, Some(json!({"magFilter": 9728, "minFilter": 9986, "wrapS": 33648, "wrapT": 33071})));
    let emissive = w.texture(in_view, Some(json!({"magFilter": 9729, "wrapS": 10497})));
    let normal = w.texture(external, None);
    w.uses_extension("KHR_texture_transform");
    let m0 = w.material(json!({
        "name": "Textured", "alphaMode": "MASK", "alphaCutoff": 0.4,
        "pbrMetallicRoughness": {"baseColorTexture": {"index": base}, "baseColorFactor": [1, 0.9, 0.8, 1]},
        "emissiveTexture": {"index": emissive, "texCoord": 1,
            "extensions": {"KHR_texture_transform": {"offset": [0.5, 0], "rotation": 0.3, "scale": [2, 2], "texCoord": 1}}},
        "emissiveFactor": [0.2, 0.2, 0.2],
        "normalTexture": {"index": normal, "scale": 0.8}
    }));
    let m1 = w.material(json!({"alphaMode": "BLEND", "doubleSided": true,
        "pbrMetallicRoughness": {"baseColorTexture": {"index": base}, "baseColorFactor": [0.5, 0.5, 1, 0.5]}}));
    let mut prim = w.primitive(&quad, Some(&[[0.0, 0.0, 1.0]; 4]), Some(&[0, 1, 2, 0, 2, 3]));
    prim["attributes"]["TEXCOORD_0"] = json!(w.floats(&[[0.0f32, 1.0], [1.0, 1.0], [1.0, 0.0], [0.0, 0.0]]));
    let uv1: Vec<u8> = [0u16, 65535, 65535, 65535, 65535, 0, 0, 0].iter().flat_map(|v| v.to_le_bytes()).collect();
    prim["attributes"]["TEXCOORD_1"] = json!(w.accessor(&uv1, 5123, "VEC2", 4, true));
    prim["attributes"]["TANGENT"] = json!(w.floats(&[[1.0f32, 0.0, 0.0, 1.0]; 4]));
    prim["attributes"]["COLOR_0"] = json!(w.floats(&[[1.0f32, 0.5, 0.5, 1.0]; 4]));
    prim["material"] = json!(m0);
    // The second primitive has no tangents (MikkTSpace's) and u8 colours.
    let mut blend = w.primitive(&quad, Some(&[[0.0, 0.0, 1.0]; 4]), Some(&[0, 1, 2, 0, 2, 3]));
    blend["attributes"]["TEXCOORD_0"] = json!(w.floats(&[[0.0f32, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]));
    blend["attributes"]["COLOR_0"] =
        json!(w.accessor(&[255, 128, 0, 0, 255, 128, 128, 0, 255, 255, 255, 255], 5121, "VEC3", 4, true));
    blend["material"] = json!(m1);
    let mesh = w.mesh(vec![prim, blend]);
    w.root(json!({"mesh": mesh, "translation": [0, 0, -2]}));
    w.push("cameras", json!({"type": "perspective", "perspective": {"yfov": 0.8, "znear": 0.1}}));
    w.root(json!({"camera": 0, "translation": [0.5, 0.5, 2]}));
    w
}

/// An f32 accessor of `data` as `count` elements of `type_`.
fn scalars(w: &mut GltfWriter, data: &[f32], type_: &str, count: usize) -> usize {
    let bytes: Vec<u8> = data.iter().flat_map(|x| x.to_le_bytes()).collect();
    w.accessor(&bytes, FLOAT, type_, count, false)
}

/// A sampler over `times` and `values` and a channel to `node`'s `path`, in animation `a`.
fn channel(w: &mut GltfWriter, a: usize, node: usize, path: &str, interpolation: &str, times: &[f32], values: &[f32]) {
    let (type_, n) = match path {
        "rotation" => ("VEC4", 4),
        "weights" => ("SCALAR", 1),
        _ => ("VEC3", 3),
    };
    let input = scalars(w, times, "SCALAR", times.len());
    let output = scalars(w, values, type_, values.len() / n);
    let anim = &mut w.json["animations"][a];
    let samplers = anim["samplers"].as_array_mut().expect("samplers");
    samplers.push(json!({"input": input, "output": output, "interpolation": interpolation}));
    let sampler = samplers.len() - 1;
    anim["channels"].as_array_mut().expect("channels").push(json!({"sampler": sampler, "target": {"node": node, "path": path}}));
}

/// Animations of every path and interpolation: translation STEP, rotation LINEAR, scale
/// CUBICSPLINE, morph weights CUBICSPLINE and LINEAR; a two-bone skin (JOINTS/WEIGHTS in two sets,
/// inverse bind matrices) and a mesh with two morph targets and default weights.
fn animated() -> GltfWriter {
    let tri = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
    let mut w = GltfWriter::new();
    w.push("animations", json!({"name": "move", "channels": [], "samplers": []}));
    w.push("animations", json!({"name": "bend", "channels": [], "samplers": []}));

    let prim = w.primitive(&tri, Some(&[[0.0, 0.0, 1.0]; 3]), None);
    let mesh = w.mesh(vec![prim]);
    let moving = w.root(json!({"mesh": mesh, "name": "Mover"}));
    channel(&mut w, 0, moving, "translation", "STEP", &[0.0, 0.3, 1.0], &[0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 1.0, 0.0]);
    channel(&mut w, 0, moving, "rotation", "LINEAR", &[0.0, 1.0], &[0.0, 0.0, 0.0, 1.0, 0.0, 0.0, S as f32, S as f32]);
    #[rustfmt::skip]
    channel(&mut w, 0, moving, "scale", "CUBICSPLINE", &[0.0, 2.0],
        &[0.0, 0.0, 0.0, 1.0, 1.0, 1.0, 1.0, 0.0, 0.0,  0.0, 1.0, 0.0, 2.0, 2.0, 2.0, 0.0, 0.0, 0.0]);

    // Two morph targets, default weights on the mesh, animated on the node.
    let mut morph = w.primitive(&tri, Some(&[[0.0, 0.0, 1.0]; 3]), Some(&[0, 1, 2]));
    let dp0 = w.vec3(&[[0.0, 0.0, 1.0]; 3]);
    let dn0 = w.vec3(&[[1.0, 0.0, 0.0]; 3]);
    let dp1 = w.vec3(&[[0.5, 0.0, 0.0], [0.0, 0.5, 0.0], [0.0, 0.0, 0.5]]);
    morph["targets"] = json!([{"POSITION": dp0, "NORMAL": dn0}, {"POSITION": dp1}]);
    let morph_mesh = w.push("meshes", json!({"primitives": [morph], "weights": [0.5, 0.25]}));
    let morphing = w.root(json!({"mesh": morph_mesh, "translation": [2, 0, 0]}));
    #[rustfmt::skip]
    channel(&mut w, 1, morphing, "weights", "CUBICSPLINE", &[0.0, 1.0],
        &[0.0, 0.0, 0.0, 0.5, 1.0, 1.0,  0.0, 0.0, 1.0, 0.0, 0.0, 0.0]);
    let still = w.root(json!({"mesh": morph_mesh, "weights": [1, 0]}));
    channel(&mut w, 1, still, "weights", "LINEAR", &[0.5, 1.5], &[0.0, 1.0, 1.0, 0.0]);

    // A two-bone skin, vertex 2's influences split over two sets.
    let mut skinned = w.primitive(&[[0.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 2.0, 0.0]], Some(&[[1.0, 0.0, 0.0]; 3]), None);
    skinned["attributes"]["JOINTS_0"] = json!(w.accessor(&[0, 0, 0, 0, 0, 1, 0, 0, 1, 0, 0, 0], U8, "VEC4", 3, false));
    skinned["attributes"]["WEIGHTS_0"] =
        json!(scalars(&mut w, &[1.0, 0.0, 0.0, 0.0, 0.5, 0.5, 0.0, 0.0, 0.25, 0.0, 0.0, 0.0], "VEC4", 3));
    let joints1: Vec<u8> = [0u16, 0, 0, 0, 0, 0, 0, 0, 1, 0, 0, 0].iter().flat_map(|v| v.to_le_bytes()).collect();
    skinned["attributes"]["JOINTS_1"] = json!(w.accessor(&joints1, U16, "VEC4", 3, false));
    skinned["attributes"]["WEIGHTS_1"] =
        json!(scalars(&mut w, &[0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.75, 0.0, 0.0, 0.0], "VEC4", 3));
    let skinned_mesh = w.mesh(vec![skinned]);
    #[rustfmt::skip]
    let ibm = scalars(&mut w, &[1.0, 0.0, 0.0, 0.0,  0.0, 1.0, 0.0, 0.0,  0.0, 0.0, 1.0, 0.0,  0.0, 0.0, 0.0, 1.0,
                                1.0, 0.0, 0.0, 0.0,  0.0, 1.0, 0.0, 0.0,  0.0, 0.0, 1.0, 0.0,  0.0, -1.0, 0.0, 1.0], "MAT4", 2);
    let bone1 = w.node(json!({"translation": [0, 1, 0], "name": "Bone1"}));
    let bone0 = w.root(json!({"children": [bone1]}));
    w.push("skins", json!({"joints": [bone0, bone1], "inverseBindMatrices": ibm, "skeleton": bone0}));
    w.root(json!({"mesh": skinned_mesh, "skin": 0, "translation": [5, 0, 0]}));
    channel(&mut w, 1, bone1, "rotation", "LINEAR", &[0.0, 1.0], &[0.0, 0.0, 0.0, 1.0, 0.0, 0.0, S as f32, S as f32]);
    channel(&mut w, 1, bone0, "translation", "LINEAR", &[0.0, 1.0], &[0.0, 0.0, 0.0, 0.0, 0.5, 0.0]);
    w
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
    bins.push((EXTERNAL_IMAGE.into(), external_image()));
    let example = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/examples/conventions.gltf");
    seeds.push(("conventions.gltf".into(), std::fs::read(example).expect("read the example")));
    (seeds, bins)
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
    // Odd mutants are drawn at a time between keys (animations, skins and morph weights sampled),
    // even ones at the rest pose.
    let rest = LoadOptions::default();
    let timed = LoadOptions { time: SceneTime { time: Some(0.4), ..SceneTime::default() }, ..LoadOptions::default() };
    // Every seed is a valid scene at both times: the mutants start from files that reach the whole loader.
    for (name, bytes) in &seeds {
        for options in [&rest, &timed] {
            if let Err(e) = load_from_slice(bytes, folder.path(), options) {
                panic!("seed {name} does not load: {e}");
            }
        }
    }
    let mut rng = Rng(0x1111_2222_3333_4444);
    let (mut loaded, mut failed) = (0, 0);
    const MUTANTS_PER_SEED: usize = 3000;
    for (s, (name, bytes)) in seeds.iter().enumerate() {
        let other = &seeds[(s + 1) % seeds.len()].1;
        for m in 0..MUTANTS_PER_SEED {
            let mutant = mutate(bytes, other, &mut rng);
            let options = if m % 2 == 1 { &timed } else { &rest };
            let result = std::panic::catch_unwind(|| load_from_slice(&mutant, folder.path(), options));
            match result {
                Ok(Ok(scene)) => {
                    for w in &scene.warnings {
                        assert!(!w.contains('\u{1b}'), "seed {name}, mutant {m}: raw ESC in the warning {w:?}");
                    }
                    loaded += 1
                }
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

/// The inputs the coverage-guided runs found (`fuzz/regressions/load/`, each a file that once
/// panicked) load or fail with a one-line error, at the rest pose and at a time.
#[test]
fn inputs_found_by_fuzzing_never_panic() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("fuzz/regressions/load");
    let folder = Path::new(env!("CARGO_MANIFEST_DIR")).join("fuzz/files");
    let mut entries: Vec<_> = std::fs::read_dir(&dir).expect("fuzz/regressions/load").map(|e| e.expect("entry").path()).collect();
    entries.sort();
    assert!(!entries.is_empty(), "no inputs in {}", dir.display());
    for path in entries {
        let bytes = std::fs::read(&path).expect("read a regression input");
        for time in [None, Some(0.0), Some(0.4), Some(1e9)] {
            let options = LoadOptions { time: SceneTime { time, ..SceneTime::default() }, ..LoadOptions::default() };
            match std::panic::catch_unwind(|| load_from_slice(&bytes, &folder, &options)) {
                Ok(Ok(_)) => {}
                Ok(Err(e)) => {
                    let message = e.to_string();
                    assert!(!message.contains('\n') && !message.contains('\u{1b}'), "{}: {message:?}", path.display());
                }
                Err(_) => panic!("{} panicked at time {time:?}", path.display()),
            }
        }
    }
}
