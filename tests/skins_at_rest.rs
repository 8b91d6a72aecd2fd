//! The rest pose (no time given) is a pose: skins applied with every joint at its own node
//! transform, morph weights from `node.weights`, else `mesh.weights` (glTF 2.0 §3.7.3,
//! §3.7.2.2), as glTF viewers draw a file when nothing animates. Small files written here whose
//! bind-space vertices are far from where their joints put them, checked against positions computed
//! by hand in the comments; and a fox written by three.js's exporter (tests/assets/fox), rendered
//! with the default camera.

mod common;
#[path = "common/gltf_writer.rs"]
mod gltf_writer;

use glam::DVec3;
use gltf_writer::{Container, GltfWriter};
use illume::aov::{self, Aov, Samples};
use illume::camera::View;
use illume::scene::{self, inspect, LoadOptions, Scene, SceneTime};
use illume::{FrameTargets, GpuScene, RenderOptions};
use serde_json::json;
use std::f64::consts::FRAC_1_SQRT_2 as S;
use std::path::Path;

const S32: f32 = S as f32;
const TOL: f64 = 1e-5;

/// A float accessor of glTF type `ty` ("VEC4", "MAT4").
fn floats(w: &mut GltfWriter, data: &[f32], ty: &str, components: usize) -> usize {
    let bytes: Vec<u8> = data.iter().flat_map(|x| x.to_le_bytes()).collect();
    let view = w.view(&bytes, None);
    w.push("accessors", json!({"bufferView": view, "componentType": 5126, "count": data.len() / components, "type": ty}))
}

/// An unsigned-byte VEC4 accessor (JOINTS_0).
fn joints(w: &mut GltfWriter, data: &[[u8; 4]]) -> usize {
    let bytes: Vec<u8> = data.iter().flatten().copied().collect();
    let view = w.view(&bytes, None);
    w.push("accessors", json!({"bufferView": view, "componentType": 5121, "count": data.len(), "type": "VEC4"}))
}

/// The column-major MAT4 T(x, y, z).
fn translation(x: f32, y: f32, z: f32) -> [f32; 16] {
    [1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, x, y, z, 1.0]
}

fn load(path: &Path, time: Option<f64>) -> Scene {
    let options = LoadOptions { time: SceneTime { time, ..SceneTime::default() }, ..LoadOptions::default() };
    scene::load_with(path, &options).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn load_written(w: &GltfWriter, time: Option<f64>) -> Scene {
    let dir = tempfile::tempdir().expect("temp dir");
    load(&w.write(dir.path(), "rest", Container::Glb), time)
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

/// Two joints: joint 0 a root at (1,2,0), joint 1 its child turned 90° about z. Both inverse bind
/// matrices are T(−100,0,0): the mesh was bound 100 units along +x of where its joints are. The
/// mesh node sits at (50,0,0), which must not show (only the joints place a skinned mesh).
/// `corners` are the bind-space positions, `influences` each vertex's (joint 0, joint 1) weights.
fn two_joints(corners: &[[f32; 3]], influences: &[[f32; 2]], indices: &[u32]) -> GltfWriter {
    let mut w = GltfWriter::new();
    let mut prim = w.primitive(corners, Some(&vec![[0.0, 0.0, 1.0]; corners.len()]), Some(indices));
    let ids = joints(&mut w, &vec![[0, 1, 0, 0]; corners.len()]);
    let weights: Vec<f32> = influences.iter().flat_map(|&[a, b]| [a, b, 0.0, 0.0]).collect();
    let weights = floats(&mut w, &weights, "VEC4", 4);
    prim["attributes"]["JOINTS_0"] = json!(ids);
    prim["attributes"]["WEIGHTS_0"] = json!(weights);
    let mesh = w.mesh(vec![prim]);
    let ibm: Vec<f32> = [translation(-100.0, 0.0, 0.0); 2].concat();
    let ibm = floats(&mut w, &ibm, "MAT4", 16);
    let joint1 = w.node(json!({"rotation": [0, 0, S32, S32]}));
    let joint0 = w.root(json!({"translation": [1, 2, 0], "children": [joint1]}));
    w.push("skins", json!({"joints": [joint0, joint1], "inverseBindMatrices": ibm}));
    w.root(json!({"mesh": mesh, "skin": 0, "translation": [50, 0, 0]}));
    w
}

#[test]
fn a_skin_at_rest_moves_its_vertices_where_the_joints_put_them() {
    // J0 = T(1,2,0)·T(−100,0,0); J1 = T(1,2,0)·Rz(90°)·T(−100,0,0), Rz mapping (x,y) to (−y,x).
    // v0 (100,0,0) on joint 0: (0,0,0) + (1,2,0) = (1,2,0).
    // v1 (101,0,0) on joint 1: (1,0,0) → (0,1,0) → (1,3,0).
    // v2 (100,1,0) half and half: ½(1,3,0) + ½(Rz(0,1,0) = (−1,0,0) → (0,2,0)) = (0.5,2.5,0).
    let w =
        two_joints(&[[100.0, 0.0, 0.0], [101.0, 0.0, 0.0], [100.0, 1.0, 0.0]], &[[1.0, 0.0], [0.0, 1.0], [0.5, 0.5]], &[0, 1, 2]);
    let expected = [DVec3::new(1.0, 2.0, 0.0), DVec3::new(1.0, 3.0, 0.0), DVec3::new(0.5, 2.5, 0.0)];
    let rest = load_written(&w, None);
    let mut worst = 0.0f64;
    for (i, e) in expected.iter().enumerate() {
        let err = error(position(&rest, i), *e);
        assert!(err < TOL, "rest, vertex {i}: {} (hand-computed {e}; unskinned it would be at x ≥ 150)", position(&rest, i));
        worst = worst.max(err);
    }
    // The scene's bounds (which the default camera frames) are the posed vertices'.
    let (lo, hi) = rest.bounds().expect("bounds");
    assert!(error(lo, DVec3::new(0.5, 2.0, 0.0)) < TOL && error(hi, DVec3::new(1.0, 3.0, 0.0)) < TOL, "bounds {lo} {hi}");
    // A time on a file without animations poses nothing more: the same vertices.
    let at = load_written(&w, Some(1.0));
    for i in 0..3 {
        assert_eq!(rest.vertices[i].position, at.vertices[i].position, "vertex {i}: rest vs a time");
    }
    println!("skin at rest: largest vertex error {worst:.2e}");
}

#[test]
fn inspect_reports_the_triangles_and_bounds_of_the_skinned_rest_pose() {
    let w =
        two_joints(&[[100.0, 0.0, 0.0], [101.0, 0.0, 0.0], [100.0, 1.0, 0.0]], &[[1.0, 0.0], [0.0, 1.0], [0.5, 0.5]], &[0, 1, 2]);
    let dir = tempfile::tempdir().expect("temp dir");
    let path = w.write(dir.path(), "rest", Container::Glb);
    let i = inspect::inspect(&path, &LoadOptions::default()).expect("inspect");
    assert!(i.render.loads && i.render.triangles == 1 && i.render.vertices == 3, "{:?}", i.render);
    // The bounds of the posed vertices (hand-computed in the test above), not the bind space's
    // [100, 101] × [0, 1] nor the mesh node's [150, 151] × [0, 1].
    let [lo, hi] = i.render.bounds.expect("bounds");
    assert!(error(DVec3::from(lo), DVec3::new(0.5, 2.0, 0.0)) < TOL, "{lo:?}");
    assert!(error(DVec3::from(hi), DVec3::new(1.0, 3.0, 0.0)) < TOL, "{hi:?}");
    // Skins and their vertex attributes are applied, so not among the ignored features.
    assert!(!i.ignored.iter().any(|x| x.feature.contains("skins") || x.feature.contains("JOINTS")), "{:?}", i.ignored);
}

#[test]
fn morph_weights_at_rest_from_the_node_else_the_mesh() {
    // One target moving z by 2 (vertex 2: by 4), no animation.
    let morphed = |node_weights: Option<[f32; 1]>| {
        let mut w = GltfWriter::new();
        let mut prim = w.primitive(&[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]], Some(&[[0.0, 0.0, 1.0]; 3]), None);
        let dp = w.vec3(&[[0.0, 0.0, 2.0], [0.0, 0.0, 2.0], [0.0, 0.0, 4.0]]);
        prim["targets"] = json!([{"POSITION": dp}]);
        let mesh = w.push("meshes", json!({"primitives": [prim], "weights": [0.5]}));
        let mut node = json!({"mesh": mesh, "translation": [0, 0, -3]});
        if let Some(weights) = node_weights {
            node["weights"] = json!(weights);
        }
        w.root(node);
        load_written(&w, None)
    };
    // mesh.weights 0.5: z = −3 + 0.5·2 = −2; vertex 2: −3 + 0.5·4 = −1.
    let s = morphed(None);
    assert!(error(position(&s, 0), DVec3::new(0.0, 0.0, -2.0)) < TOL, "{}", position(&s, 0));
    assert!(error(position(&s, 2), DVec3::new(0.0, 1.0, -1.0)) < TOL, "{}", position(&s, 2));
    // node.weights 0.25 overrides mesh.weights: z = −3 + 0.5 = −2.5; vertex 2: −3 + 1 = −2.
    let s = morphed(Some([0.25]));
    assert!(error(position(&s, 0), DVec3::new(0.0, 0.0, -2.5)) < TOL, "{}", position(&s, 0));
    assert!(error(position(&s, 2), DVec3::new(0.0, 1.0, -2.0)) < TOL, "{}", position(&s, 2));
}

#[test]
fn a_morphed_skin_at_rest_is_morphed_then_skinned() {
    // The two-joint file's v0 (100,0,0) on joint 0, with a target moving it by (0,0,2) and
    // mesh.weights [0.5]: bind (100,0,1), then J0: (1,2,1).
    let mut w =
        two_joints(&[[100.0, 0.0, 0.0], [101.0, 0.0, 0.0], [100.0, 1.0, 0.0]], &[[1.0, 0.0], [0.0, 1.0], [0.5, 0.5]], &[0, 1, 2]);
    let dp = w.vec3(&[[0.0, 0.0, 2.0], [0.0; 3], [0.0; 3]]);
    w.json["meshes"][0]["primitives"][0]["targets"] = json!([{"POSITION": dp}]);
    w.json["meshes"][0]["weights"] = json!([0.5]);
    let s = load_written(&w, None);
    assert!(error(position(&s, 0), DVec3::new(1.0, 2.0, 1.0)) < TOL, "{}", position(&s, 0));
}

#[test]
fn a_files_tangents_follow_the_skin() {
    // All three vertices on joint 1 (turned 90° about z), TANGENT (1,0,0,1); the mesh node is also
    // turned 90° about x, which must not show. COLOR_0 makes the scene carry surface inputs.
    let mut w = two_joints(&[[100.0, 0.0, 0.0], [101.0, 0.0, 0.0], [100.0, 1.0, 0.0]], &[[0.0, 1.0]; 3], &[0, 1, 2]);
    let tangents = w.floats(&[[1.0, 0.0, 0.0, 1.0]; 3]);
    let colors = w.floats(&[[1.0, 1.0, 1.0, 1.0]; 3]);
    w.json["meshes"][0]["primitives"][0]["attributes"]["TANGENT"] = json!(tangents);
    w.json["meshes"][0]["primitives"][0]["attributes"]["COLOR_0"] = json!(colors);
    w.json["nodes"][2]["rotation"] = json!([S32, 0, 0, S32]);
    let s = load_written(&w, None);
    // J1's linear part is Rz(90°): (1,0,0) → (0,1,0), w unchanged (no mirroring).
    for v in 0..3 {
        let t = s.surface[v].tangent.map(f64::from);
        assert!(error(DVec3::new(t[0], t[1], t[2]), DVec3::Y) < TOL && t[3] == 1.0, "vertex {v}: tangent {t:?}");
    }
    // Positions agree: v1 (101,0,0) → (1,0,0) → (0,1,0) → (1,3,0).
    assert!(error(position(&s, 1), DVec3::new(1.0, 3.0, 0.0)) < TOL, "{}", position(&s, 1));
}

/// Which pixels a surface covers, from the coverage AOV.
fn coverage(scene: &Scene, view: &View, what: &str) -> Vec<bool> {
    let ctx = common::gpu::context();
    let gpu = GpuScene::new(&ctx, scene).expect("upload");
    let options = aov::frame_options(&RenderOptions::default(), &[Aov::Coverage]);
    let targets = FrameTargets::new(&ctx, view.width, view.height, options.layout).expect("targets");
    let out = ctx.render_into(scene, &gpu, view, &options, &targets).expect("render");
    common::gpu::assert_clean(&ctx, what);
    let layers = aov::layers(&[Aov::Coverage], out.gbuffer.as_ref().expect("G-buffer read back"), view, scene).expect("layers");
    match &layers[0].channels[..] {
        [(_, Samples::F32(v))] => v.iter().map(|&c| c == 1.0).collect(),
        _ => panic!("coverage: not one f32 channel"),
    }
}

/// A 1 × 1 square bound around (100.5, 0.5, 0), all on joint 0: at rest it spans [1,2] × [2,3].
/// An orthographic camera at (1.5, 2.5, 10) with ymag 2 (4 units over 64 pixels, 16 per unit)
/// sees it as the 16 × 16 pixels around the image centre; unskinned it would be 148 units away.
#[test]
fn a_skinned_square_at_rest_is_drawn_where_its_joint_is() {
    let mut w = two_joints(
        &[[100.0, 0.0, 0.0], [101.0, 0.0, 0.0], [101.0, 1.0, 0.0], [100.0, 1.0, 0.0]],
        &[[1.0, 0.0]; 4],
        &[0, 1, 2, 0, 2, 3],
    );
    w.push("cameras", json!({"type": "orthographic", "orthographic": {"xmag": 2, "ymag": 2, "znear": 0.1, "zfar": 100}}));
    w.root(json!({"camera": 0, "translation": [1.5, 2.5, 10]}));
    let scene = load_written(&w, None);
    let view = View::new(&scene.cameras[0], 64, 64);
    let covered = coverage(&scene, &view, "skinned square");
    let n = covered.iter().filter(|&&c| c).count();
    let (sx, sy) = covered
        .iter()
        .enumerate()
        .filter(|(_, &c)| c)
        .fold((0.0, 0.0), |(x, y), (i, _)| (x + (i % 64) as f64 + 0.5, y + (i / 64) as f64 + 0.5));
    assert_eq!(n, 256, "the square covers 16 × 16 pixels at rest, found {n}");
    assert_eq!((sx / 256.0, sy / 256.0), (32.0, 32.0), "its centroid is the image centre");
}

const FOX: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/assets/fox/Fox.glb");

/// The fox's skinned rest pose, computed outside illume (an f64 numpy walk of the file: node world
/// matrices, joint matrices world × inverseBindMatrix, Σ weight · joint · vertex): bounds and two
/// vertices (0 and the tail's 1727; the file has no indices and no normals, so scene vertex i is
/// the file's vertex i). Unskinned, the bounds are ±12.5927 in x and vertex 1727 is (0, 56.0197,
/// 66.6243).
const FOX_LO: [f64; 3] = [-11.595142, -0.130963, -83.880785];
const FOX_HI: [f64; 3] = [19.586938, 76.965178, 66.276699];
const FOX_VERTICES: [(usize, [f64; 3]); 2] = [(0, [2.054223, 33.28621, -20.494752]), (1727, [8.985273, 51.516538, 65.916059])];

#[test]
fn the_fox_at_rest_is_its_skinned_pose() {
    let fox = load(Path::new(FOX), None);
    assert_eq!(fox.vertices.len(), 1728);
    let (lo, hi) = fox.bounds().expect("bounds");
    assert!(error(lo, DVec3::from(FOX_LO)) < 1e-4 && error(hi, DVec3::from(FOX_HI)) < 1e-4, "fox bounds {lo} {hi}");
    for (i, e) in FOX_VERTICES {
        assert!(error(position(&fox, i), DVec3::from(e)) < 1e-4, "fox vertex {i}: {} vs {e:?}", position(&fox, i));
    }
    let i = inspect::inspect(Path::new(FOX), &LoadOptions::default()).expect("inspect");
    let [ilo, ihi] = i.render.bounds.expect("inspect bounds");
    assert_eq!((DVec3::from(ilo), DVec3::from(ihi)), (lo, hi), "inspect's bounds are the loaded scene's");
}

/// With the default camera (no camera in the file: one framing the scene's bounds), the fox at
/// rest covers a sensible share of a 320 × 240 image, and that camera looks at the centre of the
/// skinned bounds (not the bind space's, whose centre is 4 units off in x, 1 in y, 1.9 in z).
#[test]
fn the_fox_at_rest_fills_the_default_cameras_view() {
    let fox = load(Path::new(FOX), None);
    assert!(fox.cameras.is_empty());
    let camera = illume::choose_camera(&fox, None).expect("default camera");
    let view = View::new(&camera, 320, 240);
    let centre = (DVec3::from(FOX_LO) + DVec3::from(FOX_HI)) / 2.0;
    let forward = view.camera_to_world.transform_vector3(DVec3::NEG_Z).normalize();
    let off_axis = (centre - view.eye()).reject_from(forward).length();
    assert!(off_axis < 1e-3, "the default camera's axis passes {off_axis} units from the skinned bounds' centre {centre}");
    let covered = coverage(&fox, &view, "fox");
    let n = covered.iter().filter(|&&c| c).count();
    println!("fox at rest, default camera, 320×240: {n} pixels covered");
    assert!((320 * 240 / 25..320 * 240 / 2).contains(&n), "the fox covers {n} of {} pixels", 320 * 240);
}
