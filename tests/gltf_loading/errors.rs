//! Bad input: every failure is an `Err` (never a panic) whose message is one line naming the problem.

use super::gltf_writer::{Container, GltfWriter};
use illume::scene::{LoadOptions, PathPolicy};
use serde_json::{json, Value};
use std::path::Path;

/// Loads `path`, expecting an error that is one line and contains every word in `words`.
fn assert_error(path: &Path, words: &[&str]) {
    let message = match illume::scene::load(path) {
        Ok(_) => panic!("{} loaded, but should have failed with {words:?}", path.display()),
        Err(e) => e.to_string(),
    };
    assert!(!message.contains('\n'), "not one line: {message:?}");
    for word in words {
        assert!(message.contains(word), "{message:?} should contain {word:?}");
    }
}

/// A valid one-triangle file; `tweak` then breaks it.
fn triangle(positions: [[f32; 3]; 3], normals: Option<[[f32; 3]; 3]>, tweak: impl FnOnce(&mut GltfWriter)) -> GltfWriter {
    let mut w = GltfWriter::new();
    let prim = w.primitive(&positions, normals.as_ref().map(|n| &n[..]), Some(&[0, 1, 2]));
    let mesh = w.mesh(vec![prim]);
    w.root(json!({"mesh": mesh}));
    tweak(&mut w);
    w
}

const TRI: [[f32; 3]; 3] = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];

fn check(w: &GltfWriter, container: Container, words: &[&str]) {
    let dir = tempfile::tempdir().expect("temp dir");
    assert_error(&w.write(dir.path(), "bad", container), words);
}

fn check_bytes(bytes: &[u8], words: &[&str]) {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("bad.gltf");
    std::fs::write(&path, bytes).expect("write");
    assert_error(&path, words);
}

#[test]
fn missing_file() {
    assert_error(Path::new("/nonexistent/illume/scene.gltf"), &["/nonexistent/illume/scene.gltf", "cannot read file"]);
}

#[test]
fn not_gltf_malformed_json_and_broken_glb() {
    check_bytes(b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR", &["not a glTF file"]);
    check_bytes(br#"{"asset": {"version": "2.0"}, "nodes": [{"#, &["malformed JSON"]);
    check_bytes(br#"{"nodes": []}"#, &["malformed JSON", "asset"]);
    check_bytes(br#"{"asset": {"version": "2.0"}, "scenes": [{"nodes": [3]}]}"#, &["invalid glTF", "scenes[0].nodes[0]"]);
    check_bytes(b"glTF\x02\x00\x00\x00\x08\x00\x00\x00", &["malformed GLB"]);
    let w = triangle(TRI, None, |_| {});
    let dir = tempfile::tempdir().expect("temp dir");
    let path = w.write(dir.path(), "cut", Container::Glb);
    let bytes = std::fs::read(&path).expect("read");
    std::fs::write(&path, &bytes[..bytes.len() - 8]).expect("truncate");
    assert_error(&path, &["malformed GLB"]);
}

#[test]
fn accessor_or_view_past_the_end_of_its_data() {
    let w = triangle(TRI, None, |w| w.json["accessors"][0]["count"] = json!(100));
    check(&w, Container::Embedded, &["accessor 0 (POSITION of mesh 0 primitive 0) reads past the end of buffer view 0"]);
    let w = triangle(TRI, None, |w| w.json["accessors"][1]["byteOffset"] = json!(8));
    check(&w, Container::Glb, &["accessor 1 (indices of mesh 0 primitive 0) reads past the end of buffer view 1"]);
    let w = triangle(TRI, None, |w| w.json["bufferViews"][0]["byteLength"] = json!(4096));
    check(&w, Container::External, &["buffer view 0 reaches past the end of buffer 0"]);
    let w = triangle(TRI, None, |w| w.json["bufferViews"][0]["byteStride"] = json!(4));
    check(&w, Container::Embedded, &["byteStride 4 is smaller"]);
}

#[test]
fn buffer_shorter_than_declared() {
    let mut w = triangle(TRI, None, |_| {});
    let uri = w.finished_json(Container::Embedded, "")["buffers"][0]["uri"].clone();
    w.json["buffers"] = json!([{"uri": uri, "byteLength": 1000}]);
    check(&w, Container::Embedded, &["buffer 0", "fewer bytes than its byteLength 1000"]);
}

#[test]
fn index_out_of_range() {
    let mut w = GltfWriter::new();
    let mut prim = w.primitive(&TRI, None, None);
    prim["indices"] = json!(w.indices(&[0, 1, 7], super::gltf_writer::U16));
    let mesh = w.mesh(vec![prim]);
    w.root(json!({"mesh": mesh}));
    check(&w, Container::Embedded, &["mesh 0 primitive 0: triangle 0 has an index out of range (the primitive has 3 vertices)"]);
}

#[test]
fn nan_or_infinity_in_positions_and_normals() {
    let w = triangle([[0.0, 0.0, 0.0], [f32::NAN, 0.0, 0.0], [0.0, 1.0, 0.0]], None, |w| {
        w.json["meshes"][0]["name"] = json!("Sphere")
    });
    check(&w, Container::Embedded, &["NaN in POSITION of mesh 0 'Sphere' primitive 0"]);
    let w = triangle(TRI, Some([[0.0, 0.0, 1.0], [0.0, f32::NAN, 1.0], [0.0, 0.0, 1.0]]), |_| {});
    check(&w, Container::Embedded, &["NaN in NORMAL of mesh 0 primitive 0"]);
    let w = triangle(TRI, Some([[0.0, 0.0, f32::INFINITY]; 3]), |_| {});
    check(&w, Container::Embedded, &["infinity in NORMAL"]);
    // Finite in the file, but not after the node transform in f32.
    let w = triangle([[0.0, 0.0, 0.0], [1e30, 0.0, 0.0], [0.0, 1.0, 0.0]], None, |w| {
        w.json["nodes"][0]["scale"] = json!([1e20, 1, 1])
    });
    check(&w, Container::Embedded, &["POSITION of mesh 0 primitive 0 is not finite after the node transform"]);
}

#[test]
fn non_finite_light_parameters() {
    // JSON has no NaN literal; 1e39 overflows the f32 the KHR schema uses and becomes +∞.
    let light = |l: Value| {
        triangle(TRI, None, move |w| {
            let i = w.light(l);
            w.root(json!({"extensions": {"KHR_lights_punctual": {"light": i}}}));
        })
    };
    check(
        &light(json!({"type": "point", "name": "Key", "intensity": 1e39})),
        Container::Embedded,
        &["light 0 'Key': intensity is not finite"],
    );
    check(&light(json!({"type": "point", "color": [1, 1e39, 1]})), Container::Embedded, &["light 0: color"]);
    check(&light(json!({"type": "point", "range": 0})), Container::Embedded, &["light 0: range"]);
    check(
        &light(json!({"type": "point", "extras": {"attenuation": [0, 0, 0]}})),
        Container::Embedded,
        &["extras.attenuation", "all zero"],
    );
    check(&light(json!({"type": "point", "extras": {"attenuation": [1, -1, 0]}})), Container::Embedded, &["extras.attenuation"]);
    check(
        &light(json!({"type": "spot", "spot": {}, "extras": {"spotExponent": "sharp"}})),
        Container::Embedded,
        &["extras.spotExponent"],
    );
    let cones = json!({"type": "spot", "spot": {"innerConeAngle": 0.5, "outerConeAngle": 0.2}});
    check(&light(cones), Container::Embedded, &["light 0", "cone angles"]);
}

#[test]
fn invalid_materials_and_cameras() {
    let w = triangle(TRI, None, |w| {
        w.push("materials", json!({"name": "Paint", "extras": {"ks": "red"}}));
        w.json["meshes"][0]["primitives"][0]["material"] = json!(0);
    });
    check(&w, Container::Embedded, &["material 0 'Paint'", "extras.ks"]);
    let camera = |c: Value| {
        triangle(TRI, None, move |w| {
            w.push("cameras", c);
            w.root(json!({"camera": 0}));
        })
    };
    check(
        &camera(json!({"type": "perspective", "perspective": {"yfov": 4, "znear": 0.1}})),
        Container::Embedded,
        &["camera 0", "yfov"],
    );
    check(
        &camera(json!({"type": "perspective", "perspective": {"yfov": 1, "znear": 1, "zfar": 0.5}})),
        Container::Embedded,
        &["zfar"],
    );
    check(
        &camera(json!({"type": "orthographic", "orthographic": {"xmag": 1, "ymag": 0, "znear": 0, "zfar": 1}})),
        Container::Embedded,
        &["ymag"],
    );
    // The gltf crate unwraps the object the type names: found by the fuzzer as a panic.
    check(
        &camera(json!({"type": "orthographic", "perspective": {"yfov": 0.7, "znear": 0.05}})),
        Container::Embedded,
        &["camera 0", "its type is orthographic and it has no orthographic object"],
    );
    check(&camera(json!({"type": "perspective"})), Container::Embedded, &["cameras[0]", "Missing data"]);
}

#[test]
fn missing_external_bin() {
    let w = triangle(TRI, None, |_| {});
    let dir = tempfile::tempdir().expect("temp dir");
    let path = w.write(dir.path(), "ext", Container::External);
    std::fs::remove_file(dir.path().join("ext.bin")).expect("remove .bin");
    assert_error(&path, &["buffer 0: cannot read external buffer", "ext.bin"]);
}

#[test]
fn lines_and_points_are_rejected() {
    for (mode, name) in [(0, "Points"), (1, "Lines"), (3, "LineStrip")] {
        let w = triangle(TRI, None, |w| w.json["meshes"][0]["primitives"][0]["mode"] = json!(mode));
        check(
            &w,
            Container::Embedded,
            &[&format!("mesh 0 primitive 0: mode {name} is not supported (triangles, strips and fans are)")],
        );
    }
}

#[test]
fn broken_node_hierarchies() {
    let w = triangle(TRI, None, |w| {
        w.node(json!({"children": [2]}));
        w.node(json!({"children": [1]}));
        w.json["scenes"][0]["nodes"] = json!([0, 1]);
    });
    check(&w, Container::Embedded, &["node", "reached twice"]);
    let w = triangle(TRI, None, |w| w.json["nodes"][0]["rotation"] = json!([0, 0, 0, 0]));
    check(&w, Container::Embedded, &["node 0", "rotation"]);
    let w = triangle(TRI, None, |w| w.json["scenes"] = json!([]));
    let mut w = w;
    w.json.as_object_mut().map(|o| o.remove("scene"));
    check(&w, Container::Embedded, &["defines no scene"]);
}

#[test]
fn dangling_position_reference_is_an_error_not_a_panic() {
    // gltf-json 1.4's own validation would index `accessors` with this and panic.
    let w = triangle(TRI, None, |w| w.json["meshes"][0]["primitives"][0]["attributes"]["POSITION"] = json!(99));
    check(&w, Container::Embedded, &["invalid glTF", "POSITION", "out of range"]);
}

/// A one-triangle file whose buffer is `uri` (written next to it as `file` unless None), loaded
/// with `options`.
fn load_external(uri: &str, options: &LoadOptions, setup: impl FnOnce(&Path)) -> Result<illume::Scene, String> {
    let mut w = triangle(TRI, None, |_| {});
    let dir = tempfile::tempdir().expect("temp dir");
    let folder = dir.path().join("scene");
    std::fs::create_dir(&folder).expect("scene folder");
    std::fs::write(dir.path().join("outside.bin"), &w.bin).expect("write outside.bin");
    std::fs::write(folder.join("inside.bin"), &w.bin).expect("write inside.bin");
    setup(dir.path());
    let uri = uri.replace("{dir}", dir.path().to_str().expect("UTF-8 temp path"));
    w.json["buffers"] = json!([{"uri": uri, "byteLength": w.bin.len()}]);
    let path = w.write(&folder, "scene", Container::External);
    let scene = illume::scene::load_with(&path, options).map_err(|e| e.to_string());
    if let Err(e) = &scene {
        assert!(!e.contains('\n'), "not one line: {e:?}");
    }
    scene
}

#[test]
fn buffer_uris_stay_in_the_scene_folder_unless_allowed() {
    let inside = LoadOptions::default();
    let anywhere = LoadOptions { paths: PathPolicy::Anywhere, ..LoadOptions::default() };
    let link = |dir: &Path| std::os::unix::fs::symlink(dir.join("outside.bin"), dir.join("scene/link.bin")).expect("symlink");
    assert!(load_external("inside.bin", &inside, |_| {}).is_ok());
    assert!(load_external("./sub/../inside.bin", &inside, |d| std::fs::create_dir(d.join("scene/sub")).unwrap()).is_ok());
    for (uri, why) in [
        ("../outside.bin", "leaves the folder with '..'"),
        ("..%2Foutside.bin", "leaves the folder with '..'"),
        ("{dir}/outside.bin", "is an absolute path"),
        ("file://{dir}/outside.bin", "is a file: URI"),
        ("link.bin", "leads through a symbolic link"),
    ] {
        let err = load_external(uri, &inside, link).expect_err(uri);
        assert!(err.contains(why) && err.contains("--allow-outside-paths"), "{uri}: {err}");
        assert!(load_external(uri, &anywhere, link).is_ok(), "{uri} with PathPolicy::Anywhere");
    }
}

#[test]
fn special_files_are_refused_without_blocking() {
    let anywhere = LoadOptions { paths: PathPolicy::Anywhere, ..LoadOptions::default() };
    let fifo = |d: &Path| {
        use rustix::fs::{mknodat, FileType, Mode, CWD};
        mknodat(CWD, d.join("scene/fifo.bin"), FileType::Fifo, Mode::from_raw_mode(0o600), 0).expect("mkfifo");
    };
    for (uri, kind) in [("/dev/zero", "a character device"), ("/dev/urandom", "a character device"), ("fifo.bin", "a FIFO")] {
        let err = load_external(uri, &anywhere, fifo).expect_err(uri);
        assert!(err.contains(&format!("is not a regular file ({kind})")), "{uri}: {err}");
    }
    // The scene path itself.
    for path in ["/dev/zero", "/dev/null"] {
        let err = illume::scene::load(Path::new(path)).expect_err(path).to_string();
        assert!(err.contains("is not a regular file (a character device)"), "{err}");
    }
}

#[test]
fn the_size_cap_is_checked_before_reading() {
    let small = LoadOptions { max_file_size: 16, ..LoadOptions::default() };
    let err = load_external("inside.bin", &small, |_| {}).expect_err("over the cap");
    assert!(err.contains("the 16-byte limit (--max-file-size)"), "{err}");
}

#[test]
fn errors_do_not_show_bytes_read_from_files() {
    // An index accessor over bytes that spell "root" (as /etc/passwd does): the error names the
    // accessor's position, not the value 1953460082.
    let mut w = GltfWriter::new();
    let mut prim = w.primitive(&TRI, None, None);
    prim["indices"] = json!(w.indices(&[0, 1, 2], super::gltf_writer::U32));
    let mesh = w.mesh(vec![prim]);
    w.root(json!({"mesh": mesh}));
    let at = w.bin.len() - 12;
    w.bin[at..at + 4].copy_from_slice(b"root");
    let dir = tempfile::tempdir().expect("temp dir");
    let message = illume::scene::load(&w.write(dir.path(), "leak", Container::External)).unwrap_err().to_string();
    assert!(message.contains("triangle 0 has an index out of range") && !message.contains("1953460082"), "{message}");
    // A file shorter than its byteLength: its real size is not shown.
    let mut w = triangle(TRI, None, |_| {});
    let real = w.bin.len();
    w.json["buffers"] = json!([{"uri": "short.bin", "byteLength": real + 1000}]);
    std::fs::write(dir.path().join("short.bin"), &w.bin).expect("write");
    let path = dir.path().join("short.gltf");
    std::fs::write(&path, serde_json::to_vec(&w.json).expect("JSON")).expect("write");
    let message = illume::scene::load(&path).unwrap_err().to_string();
    assert!(message.contains("is shorter than the byteLength") && !message.contains(&format!("{real} bytes")), "{message}");
}

#[test]
fn names_from_the_file_are_escaped_in_messages() {
    let w = triangle([[0.0, 0.0, 0.0], [f32::NAN, 0.0, 0.0], [0.0, 1.0, 0.0]], None, |w| {
        w.json["meshes"][0]["name"] = json!("\u{1b}[2J\u{7}evil\u{202e}")
    });
    let dir = tempfile::tempdir().expect("temp dir");
    let message = illume::scene::load(&w.write(dir.path(), "esc", Container::Embedded)).unwrap_err().to_string();
    assert!(message.contains(r"mesh 0 '\u{1b}[2J\u{7}evil\u{202e}'"), "{message:?}");
    assert!(!message.chars().any(|c| c.is_control() || c == '\u{202e}'), "{message:?}");
}

#[test]
fn byte_order_mark_extension_paths_and_kd_range() {
    // A UTF-8 BOM before the JSON: accepted (glTF-Validator warns and reads on).
    let w = triangle(TRI, None, |_| {});
    let json = serde_json::to_vec(&w.finished_json(Container::Embedded, "")).expect("JSON");
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("bom.gltf");
    std::fs::write(&path, [b"\xEF\xBB\xBF".as_slice(), &json].concat()).expect("write");
    assert_eq!(illume::scene::load(&path).expect("BOM").triangle_count(), 1);
    // Schema errors inside KHR_lights_punctual name the extension as the file spells it.
    let w = triangle(TRI, None, |w| {
        w.light(json!({"type": "spot"}));
    });
    check(&w, Container::Embedded, &["extensions.KHR_lights_punctual.lights[0]"]);
    // kd finite in f64 but not in f32: reported as kd (ka is derived from it).
    let w = triangle(TRI, None, |w| {
        w.push("materials", json!({"extras": {"kd": [1e39, 0, 0]}}));
        w.json["meshes"][0]["primitives"][0]["material"] = json!(0);
    });
    check(&w, Container::Embedded, &["material 0", "extras.kd"]);
}

#[test]
fn positions_and_near_planes_f32_cannot_use_are_errors_naming_the_value() {
    let w = triangle(TRI, None, |w| w.json["nodes"][0]["translation"] = json!([3e38, 0, 0]));
    check(&w, Container::Embedded, &["beyond ±2^62"]);
    let w = triangle(TRI, None, |w| {
        w.push("cameras", json!({"type": "perspective", "perspective": {"yfov": 0.8, "znear": 1e-38}}));
        w.root(json!({"camera": 0, "translation": [0, 0, 2]}));
    });
    check(&w, Container::Embedded, &["camera 0", "znear 1", "e-38", "smallest normal f32"]);
}

#[test]
fn an_animation_channel_aimed_at_a_node_that_does_not_exist_is_an_error_not_a_panic() {
    let w = triangle(TRI, None, |w| {
        let times = w.floats(&[[0.0f32], [1.0]]);
        let values = w.floats(&[[0.0f32, 0.0, 0.0], [1.0, 0.0, 0.0]]);
        w.push(
            "animations",
            json!({"samplers": [{"input": times, "output": values}], "channels": [{"sampler": 0, "target": {"node": 7, "path": "translation"}}]}),
        );
    });
    check(&w, Container::Embedded, &["animations[0].channels[0].target.node: Index out of range"]);
}
