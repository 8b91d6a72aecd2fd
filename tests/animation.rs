//! `--time`: animations, skins and morph targets, on small files written here (JSON + base64 buffer),
//! against answers computed by hand in the comments. The GPU test at the end renders an animated
//! marker and finds it in the image where the hand-computed pose puts it.

mod common;
#[path = "common/gltf_writer.rs"]
mod gltf_writer;

use glam::{DMat4, DVec3, DVec4};
use gltf_writer::{Container, GltfWriter};
use illume::camera::View;
use illume::scene::{self, AnimationSelection, LoadOptions, Scene, SceneTime};
use illume::{GpuScene, RenderOptions};
use serde_json::{json, Value};
use std::f64::consts::FRAC_1_SQRT_2 as S;

const S32: f32 = S as f32;

/// A float accessor of glTF type `ty` ("SCALAR", "VEC3", "VEC4", "MAT4").
fn floats(w: &mut GltfWriter, data: &[f32], ty: &str, components: usize) -> usize {
    let bytes: Vec<u8> = data.iter().flat_map(|x| x.to_le_bytes()).collect();
    let view = w.view(&bytes, None);
    w.push("accessors", json!({"bufferView": view, "componentType": 5126, "count": data.len() / components, "type": ty}))
}

/// An unsigned-byte VEC4 accessor (JOINTS_n).
fn joints(w: &mut GltfWriter, data: &[[u8; 4]]) -> usize {
    let bytes: Vec<u8> = data.iter().flatten().copied().collect();
    let view = w.view(&bytes, None);
    w.push("accessors", json!({"bufferView": view, "componentType": 5121, "count": data.len(), "type": "VEC4"}))
}

/// One channel's sampler and target, appended to animation `animation` (created when absent).
fn channel(w: &mut GltfWriter, animation: usize, node: usize, path: &str, interpolation: &str, times: &[f32], values: &[f32]) {
    let (ty, n) = match path {
        "rotation" => ("VEC4", 4),
        "weights" => ("SCALAR", 1),
        _ => ("VEC3", 3),
    };
    let input = floats(w, times, "SCALAR", 1);
    let output = floats(w, values, ty, n);
    if w.json["animations"].get(animation).is_none() {
        w.push("animations", json!({"channels": [], "samplers": []}));
    }
    let a = &mut w.json["animations"][animation];
    let samplers = a["samplers"].as_array_mut().expect("samplers");
    samplers.push(json!({"input": input, "output": output, "interpolation": interpolation}));
    let sampler = samplers.len() - 1;
    a["channels"].as_array_mut().expect("channels").push(json!({"sampler": sampler, "target": {"node": node, "path": path}}));
}

/// The triangle (0,0,0), (1,0,0), (0,1,0) with normal +z.
fn triangle(w: &mut GltfWriter) -> usize {
    let prim = w.primitive(&[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]], Some(&[[0.0, 0.0, 1.0]; 3]), None);
    w.mesh(vec![prim])
}

fn load_at(w: &GltfWriter, time: Option<f64>, animation: AnimationSelection) -> Result<Scene, String> {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = w.write(dir.path(), "animated", Container::Embedded);
    let options = LoadOptions { time: SceneTime { time, animation }, ..LoadOptions::default() };
    scene::load_with(&path, &options).map_err(|e| e.to_string())
}

fn posed(w: &GltfWriter, t: f64) -> Scene {
    load_at(w, Some(t), AnimationSelection::All).unwrap_or_else(|e| panic!("at t = {t}: {e}"))
}

fn position(s: &Scene, i: usize) -> DVec3 {
    DVec3::from(s.vertices[i].position.map(f64::from))
}

/// The largest componentwise difference, NaN counting as a failure.
fn error(a: DVec3, b: DVec3) -> f64 {
    let d = (a - b).abs().max_element();
    if d.is_nan() {
        f64::INFINITY
    } else {
        d
    }
}

const TOL: f64 = 1e-6;

#[test]
fn each_interpolation_between_at_and_outside_the_keys() {
    let mut worst = 0.0f64;
    // LINEAR translation: (0,0,0) at t=1 → (4,2,0) at t=3.
    let mut w = GltfWriter::new();
    let mesh = triangle(&mut w);
    let node = w.root(json!({"mesh": mesh}));
    channel(&mut w, 0, node, "translation", "LINEAR", &[1.0, 3.0], &[0.0, 0.0, 0.0, 4.0, 2.0, 0.0]);
    for (t, expected) in [
        (0.0, [0.0, 0.0, 0.0]),
        (1.0, [0.0; 3]),
        (1.5, [1.0, 0.5, 0.0]),
        (2.0, [2.0, 1.0, 0.0]),
        (3.0, [4.0, 2.0, 0.0]),
        (9.0, [4.0, 2.0, 0.0]),
    ] {
        let e = error(position(&posed(&w, t), 0), DVec3::from(expected));
        worst = worst.max(e);
        assert!(e < TOL, "LINEAR translation at t = {t}: error {e}");
    }

    // STEP scale: (1,1,1) at t=0, (2,3,1) at t=2; vertex (1,0,0) → (sx,0,0), (0,1,0) → (0,sy,0).
    let mut w = GltfWriter::new();
    let mesh = triangle(&mut w);
    let node = w.root(json!({"mesh": mesh}));
    channel(&mut w, 0, node, "scale", "STEP", &[0.0, 2.0], &[1.0, 1.0, 1.0, 2.0, 3.0, 1.0]);
    for (t, sx, sy) in [(0.0, 1.0, 1.0), (1.999, 1.0, 1.0), (2.0, 2.0, 3.0), (5.0, 2.0, 3.0)] {
        let s = posed(&w, t);
        let e = error(position(&s, 1), DVec3::new(sx, 0.0, 0.0)).max(error(position(&s, 2), DVec3::new(0.0, sy, 0.0)));
        worst = worst.max(e);
        assert!(e < TOL, "STEP scale at t = {t}: error {e}");
    }

    // LINEAR rotation: identity at t=0 → 90° about z at t=1, the second key written as −q (the
    // same rotation): the shorter arc turns (1,0,0) to (cos θ, sin θ, 0) with θ = 90°·t.
    let mut w = GltfWriter::new();
    let mesh = triangle(&mut w);
    let node = w.root(json!({"mesh": mesh}));
    channel(&mut w, 0, node, "rotation", "LINEAR", &[0.0, 1.0], &[0.0, 0.0, 0.0, 1.0, 0.0, 0.0, -S32, -S32]);
    for (t, c, s) in [(0.5, S, S), (0.0, 1.0, 0.0), (1.0, 0.0, 1.0), (2.0, 0.0, 1.0)] {
        let e = error(position(&posed(&w, t), 1), DVec3::new(c, s, 0.0));
        worst = worst.max(e);
        assert!(e < TOL, "LINEAR rotation at t = {t}: error {e}");
    }
    // t = 1/3: θ = 30° (slerp is uniform in angle; a normalised lerp would give 27.2°).
    let e = error(position(&posed(&w, 1.0 / 3.0), 1), DVec3::new(3f64.sqrt() / 2.0, 0.5, 0.0));
    worst = worst.max(e);
    assert!(e < TOL, "slerp at t = 1/3: error {e}");

    // CUBICSPLINE translation over [0, 2] (td = 2): key 0 (in 0, value 0, out (1,0,0)),
    // key 1 (in (0,4,0), value (2,0,0), out 0).
    // t = 1, s = ½: h = (½, ⅛, ½, −⅛): p = ½·0 + ⅛·2·(1,0,0) + ½·(2,0,0) − ⅛·2·(0,4,0) = (1.25, −1, 0).
    // t = ½, s = ¼: h00 = 0.84375, h10 = 0.140625, h01 = 0.15625, h11 = −0.046875:
    // p = 0.140625·2·(1,0,0) + 0.15625·(2,0,0) − 0.046875·2·(0,4,0) = (0.59375, −0.375, 0).
    let mut w = GltfWriter::new();
    let mesh = triangle(&mut w);
    let node = w.root(json!({"mesh": mesh}));
    #[rustfmt::skip]
    let values = [0.0, 0.0, 0.0,  0.0, 0.0, 0.0,  1.0, 0.0, 0.0,
                  0.0, 4.0, 0.0,  2.0, 0.0, 0.0,  0.0, 0.0, 0.0];
    channel(&mut w, 0, node, "translation", "CUBICSPLINE", &[0.0, 2.0], &values);
    for (t, expected) in
        [(1.0, [1.25, -1.0, 0.0]), (0.5, [0.59375, -0.375, 0.0]), (0.0, [0.0; 3]), (2.0, [2.0, 0.0, 0.0]), (7.0, [2.0, 0.0, 0.0])]
    {
        let e = error(position(&posed(&w, t), 0), DVec3::from(expected));
        worst = worst.max(e);
        assert!(e < TOL, "CUBICSPLINE at t = {t}: error {e}");
    }
    println!("interpolations: largest position error {worst:.2e} over 20 samples");
}

#[test]
fn without_a_time_the_rest_pose_and_with_one_the_chosen_animations() {
    let mut w = GltfWriter::new();
    let mesh = triangle(&mut w);
    let node = w.root(json!({"mesh": mesh, "translation": [7, 0, 0]}));
    channel(&mut w, 0, node, "translation", "LINEAR", &[0.0, 1.0], &[1.0, 0.0, 0.0, 1.0, 0.0, 0.0]);
    channel(&mut w, 1, node, "translation", "LINEAR", &[0.0, 1.0], &[2.0, 0.0, 0.0, 2.0, 0.0, 0.0]);
    w.json["animations"][0]["name"] = json!("one");
    let x = |time, selection| load_at(&w, time, selection).map(|s| position(&s, 0).x);
    assert_eq!(x(None, AnimationSelection::All), Ok(7.0), "no time: the node's own translation");
    assert_eq!(x(Some(0.5), AnimationSelection::All), Ok(2.0), "all together: the later animation wins");
    assert_eq!(x(Some(0.5), AnimationSelection::Name("one".into())), Ok(1.0));
    assert_eq!(x(Some(0.5), AnimationSelection::parse("1")), Ok(2.0));
    let err = x(Some(0.5), AnimationSelection::Name("two".into())).unwrap_err();
    assert!(err.ends_with("animation 'two' does not exist; the file has: 0 'one', 1 (unnamed)"), "{err}");
    let err = x(Some(f64::NAN), AnimationSelection::All).unwrap_err();
    assert!(err.contains("time NaN must be a finite number of seconds >= 0"), "{err}");
}

/// Breaks a valid file whose mesh node is the given index.
type Breakage = dyn Fn(&mut GltfWriter, usize);

#[test]
fn broken_animations_are_one_line_errors() {
    let base = || {
        let mut w = GltfWriter::new();
        let mesh = triangle(&mut w);
        let node = w.root(json!({"mesh": mesh}));
        (w, node)
    };
    let cases: Vec<(Box<Breakage>, &str)> = vec![
        (
            Box::new(|w, n| channel(w, 0, n, "translation", "LINEAR", &[0.0, 1.0], &[0.0; 3])),
            "1 output elements do not match 2 keys",
        ),
        (
            Box::new(|w, n| channel(w, 0, n, "translation", "CUBICSPLINE", &[0.0, 1.0], &[0.0; 6 * 2])),
            "4 output elements do not match 2 keys × 3",
        ),
        (Box::new(|w, n| channel(w, 0, n, "scale", "STEP", &[1.0, 1.0], &[1.0; 6])), "key times must increase strictly"),
        (
            Box::new(|w, n| channel(w, 0, n, "translation", "STEP", &[0.0, 1.0], &[1.0; 12])),
            "4 output elements do not match 2 keys",
        ),
        (
            Box::new(|w, n| {
                w.json["nodes"][n]["matrix"] = json!([1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]);
                channel(w, 0, n, "translation", "LINEAR", &[0.0], &[0.0; 3]);
            }),
            "is animated but has a matrix",
        ),
        (
            Box::new(|w, n| {
                channel(w, 0, n, "translation", "LINEAR", &[0.0], &[0.0; 3]);
                let output = w.json["animations"][0]["samplers"][0]["output"].as_u64().expect("output") as usize;
                w.json["accessors"][output]["componentType"] = json!(5121);
            }),
            "must be one of",
        ),
    ];
    for (break_it, message) in cases {
        let (mut w, node) = base();
        break_it(&mut w, node);
        let err = load_at(&w, Some(0.5), AnimationSelection::All).unwrap_err();
        assert!(err.contains(message) && !err.contains('\n'), "expected '{message}', got '{err}'");
        // The rest pose does not read animations at all.
        assert!(load_at(&w, None, AnimationSelection::All).is_ok(), "rest pose of the file with '{message}'");
    }
}

/// Two bones along +y: joint 0 at the origin, joint 1 its child at (0,1,0), bound there (inverse
/// bind matrices I and T(0,−1,0)). Joint 1 turns about z, 0° at t=0 → 90° at t=1 (LINEAR). The mesh
/// node sits at (5,0,0): a skinned mesh is placed by its joints alone, so that must not show.
fn two_bone_skin() -> GltfWriter {
    let mut w = GltfWriter::new();
    #[rustfmt::skip]
    let positions = [[0.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 2.0, 0.0], [1.0, 2.0, 0.0], [0.0, 2.0, 0.0]];
    let normals = [[1.0, 0.0, 0.0]; 5];
    let mut prim = w.primitive(&positions, Some(&normals), Some(&[0, 1, 2, 1, 3, 4]));
    // Vertex 4's influences are split over two sets: 0.25 of joint 0 in set 0, 0.75 of joint 1 in set 1.
    let j0 = joints(&mut w, &[[0, 0, 0, 0], [0, 1, 0, 0], [1, 0, 0, 0], [1, 0, 0, 0], [0, 0, 0, 0]]);
    #[rustfmt::skip]
    let w0 = floats(&mut w, &[1.0, 0.0, 0.0, 0.0,  0.5, 0.5, 0.0, 0.0,  1.0, 0.0, 0.0, 0.0,  1.0, 0.0, 0.0, 0.0,  0.25, 0.0, 0.0, 0.0], "VEC4", 4);
    let j1 = joints(&mut w, &[[0, 0, 0, 0], [0, 0, 0, 0], [0, 0, 0, 0], [0, 0, 0, 0], [1, 0, 0, 0]]);
    #[rustfmt::skip]
    let w1 = floats(&mut w, &[0.0, 0.0, 0.0, 0.0,  0.0, 0.0, 0.0, 0.0,  0.0, 0.0, 0.0, 0.0,  0.0, 0.0, 0.0, 0.0,  0.75, 0.0, 0.0, 0.0], "VEC4", 4);
    prim["attributes"]["JOINTS_0"] = json!(j0);
    prim["attributes"]["WEIGHTS_0"] = json!(w0);
    prim["attributes"]["JOINTS_1"] = json!(j1);
    prim["attributes"]["WEIGHTS_1"] = json!(w1);
    let mesh = w.mesh(vec![prim]);
    #[rustfmt::skip]
    let ibm = floats(&mut w, &[1.0, 0.0, 0.0, 0.0,  0.0, 1.0, 0.0, 0.0,  0.0, 0.0, 1.0, 0.0,  0.0, 0.0, 0.0, 1.0,
                              1.0, 0.0, 0.0, 0.0,  0.0, 1.0, 0.0, 0.0,  0.0, 0.0, 1.0, 0.0,  0.0, -1.0, 0.0, 1.0], "MAT4", 16);
    let bone1 = w.node(json!({"translation": [0, 1, 0]}));
    let bone0 = w.root(json!({"children": [bone1]}));
    w.push("skins", json!({"joints": [bone0, bone1], "inverseBindMatrices": ibm}));
    w.root(json!({"mesh": mesh, "skin": 0, "translation": [5, 0, 0]}));
    channel(&mut w, 0, bone1, "rotation", "LINEAR", &[0.0, 1.0], &[0.0, 0.0, 0.0, 1.0, 0.0, 0.0, S32, S32]);
    w
}

#[test]
fn a_two_bone_skin_moves_vertices_as_computed_by_hand() {
    let w = two_bone_skin();
    // J1 = T(0,1,0)·Rz(θ)·T(0,−1,0). At θ = 90° (t = 1), Rz maps (x,y) to (−y,x):
    // (0,2,0) → (0,1,0) → (−1,0,0) → (−1,1,0); (1,2,0) → (1,1,0) → (−1,1,0) → (−1,2,0);
    // (0,1,0) half/half: ½(0,1,0) + ½(0,1,0) = (0,1,0); vertex 4: ¼(0,2,0) + ¾(−1,1,0) = (−0.75,1.25,0).
    let s = posed(&w, 1.0);
    let expected = [[0.0, 0.0, 0.0], [0.0, 1.0, 0.0], [-1.0, 1.0, 0.0], [-1.0, 2.0, 0.0], [-0.75, 1.25, 0.0]];
    let mut worst = 0.0f64;
    for (i, e) in expected.iter().enumerate() {
        let err = error(position(&s, i), DVec3::from(*e));
        assert!(err < TOL, "t = 1, vertex {i}: {:?} vs {e:?}", position(&s, i));
        worst = worst.max(err);
    }
    // Normals of joint-1 vertices turn with it: (1,0,0) → (0,1,0).
    let n = DVec3::from(s.vertices[2].normal.map(f64::from));
    assert!(error(n, DVec3::Y) < TOL, "normal {n}");
    // At θ = 45° (t = ½): (0,2,0) → (0,1,0) rotated 45° = (−√½, √½, 0) + (0,1,0).
    let s = posed(&w, 0.5);
    let err = error(position(&s, 2), DVec3::new(-S, 1.0 + S, 0.0));
    assert!(err < TOL, "t = ½: {}", position(&s, 2));
    // At rest the skin applies with every joint at its own transform (θ = 0: J0 = J1 = I), and the
    // mesh node's (5,0,0) does not show: vertex 2 stays at (0,2,0).
    let rest = load_at(&w, None, AnimationSelection::All).expect("rest pose");
    assert!(error(position(&rest, 2), DVec3::new(0.0, 2.0, 0.0)) < TOL, "rest: {}", position(&rest, 2));
    println!("two-bone skin: largest vertex error {worst:.2e}");
}

#[test]
fn morph_targets_at_default_node_and_animated_weights() {
    let morphed = |node_weights: Option<Value>, animated: bool, t: f64| {
        let mut w = GltfWriter::new();
        let mut prim = w.primitive(&[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]], Some(&[[0.0, 0.0, 1.0]; 3]), None);
        let dp = w.vec3(&[[0.0, 0.0, 2.0], [0.0, 0.0, 2.0], [0.0, 0.0, 4.0]]);
        let dn = w.vec3(&[[1.0, 0.0, 0.0]; 3]);
        prim["targets"] = json!([{"POSITION": dp, "NORMAL": dn}]);
        let mesh = w.push("meshes", json!({"primitives": [prim], "weights": [0.5]}));
        let mut node = json!({"mesh": mesh});
        if let Some(weights) = node_weights {
            node["weights"] = weights;
        }
        let node = w.root(node);
        if animated {
            channel(&mut w, 0, node, "weights", "LINEAR", &[0.0, 1.0], &[0.0, 1.0]);
        }
        posed(&w, t)
    };
    let mut worst = 0.0f64;
    let mut near = |a: DVec3, b: DVec3| {
        worst = worst.max(error(a, b));
        error(a, b) < TOL
    };
    // mesh.weights 0.5: z = 0.5·2 = 1 (vertex 2: 0.5·4 = 2); normal (0,0,1) + 0.5·(1,0,0), normalised.
    let s = morphed(None, false, 0.0);
    assert!(near(position(&s, 0), DVec3::new(0.0, 0.0, 1.0)) && near(position(&s, 2), DVec3::new(0.0, 1.0, 2.0)));
    let n = DVec3::from(s.vertices[0].normal.map(f64::from));
    assert!(near(n, DVec3::new(0.5, 0.0, 1.0).normalize()), "normal {n}");
    // node.weights 0.25 overrides: z = 0.5.
    let s = morphed(Some(json!([0.25])), false, 0.0);
    assert!(near(position(&s, 0), DVec3::new(0.0, 0.0, 0.5)));
    // Animated 0 → 1 over [0,1], at t = 0.75: z = 1.5, vertex 2: 3.
    let s = morphed(Some(json!([0.25])), true, 0.75);
    assert!(near(position(&s, 0), DVec3::new(0.0, 0.0, 1.5)) && near(position(&s, 2), DVec3::new(0.0, 1.0, 3.0)));
    println!("morph targets: largest position/normal error {worst:.2e}");
}

#[test]
fn cameras_and_lights_on_animated_nodes_move_with_them() {
    let mut w = GltfWriter::new();
    let mesh = triangle(&mut w);
    w.root(json!({"mesh": mesh, "translation": [0, 0, -5]}));
    w.push("cameras", json!({"type": "perspective", "perspective": {"yfov": 0.8, "znear": 0.1}}));
    let light = w.light(json!({"type": "point", "intensity": 1.0}));
    let lamp = w.node(json!({"translation": [0, 1, 0], "extensions": {"KHR_lights_punctual": {"light": light}}}));
    let rig = w.root(json!({"camera": 0, "translation": [0, 0, 10], "children": [lamp]}));
    // Translation (0,0,10) → (4,0,10) over [0,2] (LINEAR); rotation identity, then 90° about y from t = 0.5 (STEP).
    channel(&mut w, 0, rig, "translation", "LINEAR", &[0.0, 2.0], &[0.0, 0.0, 10.0, 4.0, 0.0, 10.0]);
    channel(&mut w, 0, rig, "rotation", "STEP", &[0.0, 0.5], &[0.0, 0.0, 0.0, 1.0, 0.0, S32, 0.0, S32]);
    let s = posed(&w, 1.0);
    // At t = 1: eye (2,0,10), R_y(90°) maps (x,y,z) to (z,y,−x): the camera looks down −z_local = (−1,0,0).
    // View matrix = (T·R)⁻¹ = Rᵀ·T⁻¹: world (1,0,10) → Rᵀ(−1,0,0) = (0,0,−1), one unit ahead;
    // world (2,3,7) → Rᵀ(0,3,−3) = (3,3,0).
    let view = View::new(&s.cameras[0], 64, 64);
    let m = view.world_to_camera();
    let mut expected = DMat4::from_cols(DVec4::new(0.0, 0.0, 1.0, 0.0), DVec4::Y, DVec4::new(-1.0, 0.0, 0.0, 0.0), DVec4::W);
    expected.w_axis = DVec4::new(10.0, 0.0, -2.0, 1.0);
    let worst = m.to_cols_array().iter().zip(expected.to_cols_array()).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    assert!(worst < TOL, "view matrix {m} vs {expected} (error {worst})");
    assert!(error(m.transform_point3(DVec3::new(1.0, 0.0, 10.0)), DVec3::NEG_Z) < TOL);
    assert!(error(m.transform_point3(DVec3::new(2.0, 3.0, 7.0)), DVec3::new(3.0, 3.0, 0.0)) < TOL);
    // The light, a child at local (0,1,0): world (2,1,10).
    assert!(error(s.lights[0].position, DVec3::new(2.0, 1.0, 10.0)) < TOL, "light at {}", s.lights[0].position);
    // Before the rotation key: the camera still looks down −z.
    let s = posed(&w, 0.25);
    let eye = s.cameras[0].camera_to_world;
    assert!(error(eye.w_axis.truncate(), DVec3::new(0.5, 0.0, 10.0)) < TOL && error(eye.z_axis.truncate(), DVec3::Z) < TOL);
    println!("animated camera: view matrix error {worst:.2e}");
}

/// A 0.5 × 0.5 white marker facing an orthographic camera (ymag 2: 4 world units over 64 pixels,
/// 16 pixels per unit) under a light from the camera, moving linearly from (−1,−1) at t=0 to
/// (1,0.5) at t=2. Its covered pixels are those whose centres lie inside it, whose edges fall on
/// pixel boundaries at every time below, so the centroid of lit pixels is exactly
/// ((x + 2)·16, (2 − y)·16).
#[test]
fn a_rendered_marker_is_where_the_hand_computed_pose_puts_it() {
    let mut w = GltfWriter::new();
    let h = 0.25f32;
    let prim = w.primitive(
        &[[-h, -h, 0.0], [h, -h, 0.0], [h, h, 0.0], [-h, h, 0.0]],
        Some(&[[0.0, 0.0, 1.0]; 4]),
        Some(&[0, 1, 2, 0, 2, 3]),
    );
    let mesh = w.mesh(vec![prim]);
    let marker = w.root(json!({"mesh": mesh}));
    channel(&mut w, 0, marker, "translation", "LINEAR", &[0.0, 2.0], &[-1.0, -1.0, 0.0, 1.0, 0.5, 0.0]);
    w.push("cameras", json!({"type": "orthographic", "orthographic": {"xmag": 2, "ymag": 2, "znear": 0.1, "zfar": 100}}));
    w.root(json!({"camera": 0, "translation": [0, 0, 10]}));
    let sun = w.light(json!({"type": "directional", "intensity": 1.0}));
    w.root(json!({"extensions": {"KHR_lights_punctual": {"light": sun}}}));
    let ctx = common::gpu::context();
    let mut worst = 0.0f64;
    for (t, x, y) in [(0.0, -1.0, -1.0), (0.5, -0.5, -0.625), (1.0, 0.0, -0.25), (1.5, 0.5, 0.125), (3.0, 1.0, 0.5)] {
        let scene = posed(&w, t);
        let gpu = GpuScene::new(&ctx, &scene).expect("upload");
        let view = View::new(&scene.cameras[0], 64, 64);
        let image = ctx.render(&scene, &gpu, &view, &RenderOptions::default()).expect("render");
        common::gpu::assert_clean(&ctx, "animated marker");
        let (mut n, mut sx, mut sy) = (0usize, 0.0, 0.0);
        for (i, p) in image.pixels.iter().enumerate() {
            assert!(p.iter().all(|c| c.is_finite()), "pixel {i} is not finite");
            if p[0] > 0.5 {
                n += 1;
                sx += (i % 64) as f64 + 0.5;
                sy += (i / 64) as f64 + 0.5;
            }
        }
        assert_eq!(n, 64, "t = {t}: the marker covers 8 × 8 pixels, found {n} lit");
        let (cx, cy) = (sx / n as f64, sy / n as f64);
        let (ex, ey) = ((x + 2.0) * 16.0, (2.0 - y) * 16.0);
        let err = (cx - ex).abs().max((cy - ey).abs());
        assert!(err <= 1e-9, "t = {t}: marker centroid ({cx}, {cy}) px, hand-computed ({ex}, {ey})");
        worst = worst.max(err);
    }
    println!("animated marker: largest centroid error {worst} px over 5 times");
}
