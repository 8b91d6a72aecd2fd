//! The glTF loader on small files written by the test itself (CPU only, no Vulkan): transforms,
//! normals, index types, containers, primitive modes and every extras convention. Bad input is in
//! `gltf_loading/errors.rs`.

#[path = "gltf_loading/errors.rs"]
mod errors;
#[path = "common/gltf_writer.rs"]
mod gltf_writer;

use glam::{DMat4, DQuat, DVec3};
use gltf_writer::{Container, GltfWriter, U16, U32, U8};
use illume::scene::{self, Attenuation, LightKind, Material, Projection, Scene, SpotFalloff};
use serde_json::json;
use std::f64::consts::FRAC_1_SQRT_2 as S;

const S32: f32 = S as f32;

fn load(w: &GltfWriter, container: Container) -> Scene {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = w.write(dir.path(), "scene", container);
    scene::load(&path).unwrap_or_else(|e| panic!("{e}"))
}

fn assert_close(actual: [f32; 3], expected: [f64; 3], what: &str) {
    let d = (DVec3::from(actual.map(f64::from)) - DVec3::from(expected)).abs().max_element();
    assert!(d < 1e-5, "{what}: {actual:?} != {expected:?}");
}

/// Face normal of the scene's triangle `t` from its emitted winding.
fn winding_normal(s: &Scene, t: usize) -> DVec3 {
    let p = |k: usize| DVec3::from(s.vertices[s.indices[3 * t + k] as usize].position.map(f64::from));
    (p(1) - p(0)).cross(p(2) - p(0)).normalize()
}

#[test]
fn hierarchy_composes_transforms_and_normals_use_the_inverse_transpose() {
    let mut w = GltfWriter::new();
    // A face on the 45° plane x + y = 1, normal (1,1,0)/√2.
    let prim = w.primitive(&[[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [1.0, 0.0, 1.0]], Some(&[[S32, S32, 0.0]; 3]), None);
    let mesh = w.mesh(vec![prim]);
    let child = w.node(json!({"mesh": mesh, "scale": [2, 1, 1]}));
    w.root(json!({"translation": [1, 2, 3], "rotation": [0, S, 0, S], "children": [child]}));
    let s = load(&w, Container::Embedded);
    // world = T(1,2,3) · R_y(90°) · S(2,1,1); R_y(90°) maps (x,y,z) to (z,y,−x).
    assert_close(s.vertices[0].position, [1.0, 2.0, 1.0], "p0");
    assert_close(s.vertices[1].position, [1.0, 3.0, 3.0], "p1");
    assert_close(s.vertices[2].position, [2.0, 2.0, 1.0], "p2");
    // Inverse-transpose: S⁻¹(1,1,0) = (0.5,1,0), rotated (0,1,−0.5), normalised. (M·n would give (0,1,−2).)
    let expected = DVec3::new(0.0, 1.0, -0.5).normalize().to_array();
    for v in &s.vertices {
        assert_close(v.normal, expected, "normal");
    }
    assert_eq!(s.indices, vec![0, 1, 2]);
    assert_eq!(s.materials, vec![Material::default()], "no glTF materials: the default one");
    assert!(winding_normal(&s, 0).dot(DVec3::from(expected)) > 0.99);
}

#[test]
fn missing_normals_become_face_normals_on_unshared_vertices() {
    let mut w = GltfWriter::new();
    let quad = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0]];
    let prim = w.primitive(&quad, None, Some(&[0, 1, 2, 0, 2, 3, 0, 1, 1]));
    let mesh = w.mesh(vec![prim]);
    w.root(json!({"mesh": mesh}));
    // The spec requires POSITION min/max; the loader does not need them and tolerates their absence.
    if let Some(accessor) = w.json["accessors"][0].as_object_mut() {
        accessor.remove("min");
        accessor.remove("max");
    }
    let s = load(&w, Container::Embedded);
    assert_eq!(s.vertices.len(), 9);
    assert_eq!(s.indices, (0..9).collect::<Vec<u32>>());
    for v in &s.vertices[..6] {
        assert_close(v.normal, [0.0, 0.0, 1.0], "face normal");
    }
    assert_close(s.vertices[4].position, [1.0, 1.0, 0.0], "second triangle");
    for v in &s.vertices[6..] {
        assert_eq!(v.normal, [0.0; 3], "degenerate triangle has no normal");
    }
}

#[test]
fn mirroring_nodes_flip_the_winding_so_front_faces_stay_counter_clockwise() {
    let mut w = GltfWriter::new();
    let tri = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
    let flat = w.primitive(&tri, None, None);
    let smooth = w.primitive(&tri, Some(&[[0.0, 0.0, 1.0]; 3]), Some(&[0, 1, 2]));
    let mesh = w.mesh(vec![flat, smooth]);
    w.root(json!({"mesh": mesh, "scale": [-1, 1, 1]}));
    let s = load(&w, Container::Embedded);
    assert_eq!(s.indices, vec![0, 1, 2, 3, 5, 4]);
    for t in 0..2 {
        let n = s.vertices[s.indices[3 * t] as usize].normal;
        assert_close(n, [0.0, 0.0, 1.0], "normal");
        assert!(winding_normal(&s, t).dot(DVec3::Z) > 0.99, "triangle {t} is counter-clockwise seen from +Z");
    }
}

#[test]
fn u8_u16_and_u32_indices_load_the_same() {
    for ty in [U8, U16, U32] {
        let mut w = GltfWriter::new();
        let quad = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0]];
        let mut prim = w.primitive(&quad, Some(&[[0.0, 0.0, 1.0]; 4]), None);
        prim["indices"] = json!(w.indices(&[0, 1, 2, 0, 2, 3], ty));
        let mesh = w.mesh(vec![prim]);
        w.root(json!({"mesh": mesh}));
        let s = load(&w, Container::Embedded);
        assert_eq!(s.indices, vec![0, 1, 2, 0, 2, 3], "component type {ty}");
        assert_eq!(s.vertices.len(), 4);
    }
}

#[test]
fn embedded_external_and_glb_containers_give_the_same_scene() {
    let mut w = GltfWriter::new();
    let prim = w.primitive(&[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]], Some(&[[0.0, 0.0, 1.0]; 3]), Some(&[0, 1, 2]));
    let mesh = w.mesh(vec![prim]);
    w.root(json!({"mesh": mesh, "translation": [0, 0, -2]}));
    let embedded = load(&w, Container::Embedded);
    assert_eq!(embedded.triangle_count(), 1);
    assert_close(embedded.vertices[1].position, [1.0, 0.0, -2.0], "translated");
    assert_eq!(load(&w, Container::External), embedded);
    assert_eq!(load(&w, Container::Glb), embedded);

    // A percent-encoded external URI names the file with the decoded name.
    let dir = tempfile::tempdir().expect("temp dir");
    std::fs::write(dir.path().join("my data.bin"), &w.bin).expect("write bin");
    w.json["buffers"] = json!([{"uri": "my%20data.bin", "byteLength": w.bin.len()}]);
    let path = w.write(dir.path(), "encoded", Container::External);
    assert_eq!(scene::load(&path).expect("percent-encoded URI"), embedded);
}

#[test]
fn strips_and_fans_become_triangle_lists() {
    let mut w = GltfWriter::new();
    let zigzag = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [1.0, 1.0, 0.0]];
    let up = Some(&[[0.0, 0.0, 1.0]; 4][..]);
    let mut strip = w.primitive(&zigzag, up, None); // no indices: 0, 1, 2, 3
    strip["mode"] = json!(5);
    let mut fan = w.primitive(&zigzag, up, Some(&[0, 1, 3, 2]));
    fan["mode"] = json!(6);
    let mesh = w.mesh(vec![strip, fan]);
    w.root(json!({"mesh": mesh}));
    let s = load(&w, Container::Embedded);
    assert_eq!(s.indices, vec![0, 1, 2, 1, 3, 2, 5, 7, 4, 7, 6, 4]);
    for t in 0..4 {
        assert!(winding_normal(&s, t).dot(DVec3::Z) > 0.99, "triangle {t} keeps the winding");
    }
}

#[test]
fn material_extras_override_the_pbr_derived_values() {
    let mut w = GltfWriter::new();
    w.push(
        "materials",
        json!({"name": "Glossy", "extras": {"ka": [0.1, 0, 0], "kd": [0.8, 0.1, 0.1], "ks": [0.5, 0.5, 0.5], "shininess": 150}}),
    );
    w.push(
        "materials",
        json!({"name": "Pbr", "doubleSided": true,
        "pbrMetallicRoughness": {"baseColorFactor": [0.2, 0.4, 0.6, 1], "roughnessFactor": 0.5},
        "extensions": {"KHR_materials_specular": {"specularFactor": 0.5, "specularColorFactor": [1, 1, 0.5]}}}),
    );
    w.json["extensionsUsed"] = json!(["KHR_materials_specular"]);
    let tri = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
    let n = Some(&[[0.0, 0.0, 1.0]; 3][..]);
    let mut a = w.primitive(&tri, n, None);
    a["material"] = json!(1);
    let b = w.primitive(&tri, n, None);
    let mut c = w.primitive(&tri, n, None);
    c["material"] = json!(0);
    let mesh = w.mesh(vec![a, b, c]);
    w.root(json!({"mesh": mesh}));
    let s = load(&w, Container::Embedded);

    let materials: Vec<u32> = s.vertices.iter().step_by(3).map(|v| v.material).collect();
    assert_eq!(materials, vec![1, 2, 0], "glTF indices kept; the default material appended");
    assert_eq!(s.materials.len(), 3);
    assert_eq!(s.materials[2], Material::default());
    let glossy = &s.materials[0];
    assert_eq!(
        (glossy.ka, glossy.kd, glossy.ks, glossy.shininess),
        (DVec3::new(0.1, 0.0, 0.0), DVec3::new(0.8, 0.1, 0.1), DVec3::splat(0.5), 150.0)
    );
    assert!(!glossy.two_sided);
    let pbr = &s.materials[1];
    assert_eq!(pbr.name.as_deref(), Some("Pbr"));
    assert!((pbr.kd - DVec3::new(0.2, 0.4, 0.6)).abs().max_element() < 1e-6);
    assert_eq!(pbr.ka, pbr.kd);
    assert!((pbr.ks - DVec3::new(0.02, 0.02, 0.01)).abs().max_element() < 1e-9, "{}", pbr.ks);
    assert!((pbr.shininess - 30.0).abs() < 1e-9);
    assert!(pbr.two_sided);
}

#[test]
fn lights_follow_the_conventions_in_traversal_order() {
    let mut w = GltfWriter::new();
    let ext = |i: usize| json!({"KHR_lights_punctual": {"light": i}});
    let point =
        w.light(json!({"type": "point", "color": [1, 0.5, 0.25], "intensity": 2, "extras": {"attenuation": [1, 0, 0.02]}}));
    let smooth = w.light(json!({"type": "spot", "range": 10, "spot": {"innerConeAngle": 0.1, "outerConeAngle": 0.4}}));
    let exponent = w.light(json!({"type": "spot", "spot": {"outerConeAngle": 0.5}, "extras": {"spotExponent": 20}}));
    let sun = w.light(json!({"type": "directional", "name": "Sun", "intensity": 0.3}));
    let default_cone = w.light(json!({"type": "spot", "spot": {}}));
    w.root(json!({"translation": [1, 2, 3], "scale": [5, 5, 5], "extensions": ext(point)}));
    let down = w.node(json!({"translation": [0, 3, 0], "rotation": [-S, 0, 0, S], "extensions": ext(smooth)}));
    w.root(json!({"scale": [2, 2, 2], "children": [down]}));
    w.root(json!({"extensions": ext(exponent)}));
    w.root(json!({"name": "SunNode", "extensions": ext(sun)}));
    w.root(json!({"name": "Cone", "extensions": ext(default_cone)}));
    let s = load(&w, Container::Embedded);
    assert_eq!(s.lights.len(), 5);
    let [p, sp, ex, sun, cone] = [0, 1, 2, 3, 4].map(|i| &s.lights[i]);

    assert_eq!(p.kind, LightKind::Point);
    assert!((p.position - DVec3::new(1.0, 2.0, 3.0)).length() < 1e-12);
    assert_eq!(p.intensity, DVec3::new(2.0, 1.0, 0.5), "color × intensity; scale ignored");
    assert_eq!(p.attenuation, Attenuation::Polynomial { kc: 1.0, kl: 0.0, kq: 0.02 });

    assert!((sp.position - DVec3::new(0.0, 6.0, 0.0)).length() < 1e-6, "{}", sp.position);
    assert!((sp.direction - DVec3::NEG_Y).length() < 1e-6, "unit despite the parent's scale: {}", sp.direction);
    assert_eq!(sp.intensity, DVec3::ONE, "KHR defaults: color 1, intensity 1");
    assert_eq!(sp.attenuation, Attenuation::Khr { range: Some(10.0) });
    let LightKind::Spot { inner_cone, outer_cone, falloff } = sp.kind else { panic!("{:?}", sp.kind) };
    assert!((inner_cone - 0.1).abs() < 1e-6 && (outer_cone - 0.4).abs() < 1e-6);
    assert_eq!(falloff, SpotFalloff::Smooth);

    let LightKind::Spot { inner_cone, outer_cone, falloff } = ex.kind else { panic!("{:?}", ex.kind) };
    assert_eq!((inner_cone, falloff), (0.0, SpotFalloff::Exponent(20.0)));
    assert!((outer_cone - 0.5).abs() < 1e-6);
    assert_eq!(ex.attenuation, Attenuation::Khr { range: None });

    assert_eq!((sun.kind, sun.name.as_deref(), sun.direction), (LightKind::Directional, Some("Sun"), DVec3::NEG_Z));
    assert!((sun.intensity - DVec3::splat(0.3)).abs().max_element() < 1e-6);

    let LightKind::Spot { outer_cone, .. } = cone.kind else { panic!("{:?}", cone.kind) };
    assert!((outer_cone - std::f64::consts::FRAC_PI_4).abs() < 1e-6, "default outer cone π/4");
    assert_eq!(cone.name.as_deref(), Some("Cone"), "unnamed light takes its node's name");
}

#[test]
fn scene_extras_give_ambient_and_background_of_the_default_scene() {
    let mut w = GltfWriter::new();
    assert_eq!((load(&w, Container::Embedded).ambient, load(&w, Container::Embedded).background), (DVec3::ZERO, DVec3::ZERO));
    w.json["scenes"][0]["extras"] = json!({"ambient": [1, 1, 1]});
    w.push("scenes", json!({"nodes": [], "extras": {"ambient": [0.05, 0.05, 0.06], "background": [0.1, 0.1, 0.2]}}));
    w.json["scene"] = json!(1);
    let s = load(&w, Container::Embedded);
    assert_eq!(s.ambient, DVec3::new(0.05, 0.05, 0.06));
    assert_eq!(s.background, DVec3::new(0.1, 0.1, 0.2));
}

#[test]
fn cameras_are_rigid_and_ordered_by_traversal() {
    let mut w = GltfWriter::new();
    w.push("cameras", json!({"type": "perspective", "perspective": {"yfov": 0.8, "znear": 0.1}}));
    w.push(
        "cameras",
        json!({"name": "ortho cam", "type": "orthographic", "orthographic": {"xmag": 4, "ymag": 2, "znear": 0, "zfar": 100}}),
    );
    let ortho = w.node(json!({"camera": 1, "translation": [0, 0, 1]}));
    w.root(json!({"name": "Persp", "camera": 0, "translation": [0, 1, 5], "rotation": [0, S, 0, S], "scale": [3, 3, 3], "children": [ortho]}));
    w.root(json!({"name": "Second", "camera": 0}));
    let s = load(&w, Container::Embedded);
    let names: Vec<_> = s.cameras.iter().map(|c| c.name.as_deref()).collect();
    assert_eq!(names, vec![Some("Persp"), Some("ortho cam"), Some("Second")]);

    let r = DQuat::from_rotation_y(std::f64::consts::FRAC_PI_2);
    let expected = DMat4::from_rotation_translation(r, DVec3::new(0.0, 1.0, 5.0));
    assert!(s.cameras[0].camera_to_world.abs_diff_eq(expected, 1e-6), "scale removed: {}", s.cameras[0].camera_to_world);
    let Projection::Perspective { yfov, znear, zfar } = s.cameras[0].projection else { panic!() };
    assert!((yfov - 0.8).abs() < 1e-6 && (znear - 0.1).abs() < 1e-6 && zfar.is_none());

    // The child sits 1 unit along the parent's scaled, rotated +Z: (3, 0, 0) from the parent.
    let t = s.cameras[1].camera_to_world.w_axis.truncate();
    assert!((t - DVec3::new(3.0, 1.0, 5.0)).length() < 1e-6, "{t}");
    assert_eq!(s.cameras[1].projection, Projection::Orthographic { ymag: 2.0, znear: 0.0, zfar: 100.0 });
    assert_eq!(s.find_camera("Second"), Some(&s.cameras[2]));
    assert_eq!(s.find_camera("1"), Some(&s.cameras[1]));
}

#[test]
fn shipped_assets_load_with_every_convention_in_use() {
    let asset =
        |p: &str| scene::load(&std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(p)).unwrap_or_else(|e| panic!("{e}"));
    for s in [asset("assets/default.gltf"), asset("assets/examples/conventions.gltf")] {
        assert!(s.triangle_count() > 100 && !s.cameras.is_empty());
        assert!(s.ambient.min_element() > 0.0 && s.background.min_element() > 0.0);
        assert!(s.lights.iter().any(|l| l.kind == LightKind::Directional));
        assert!(s.lights.iter().any(|l| matches!(l.attenuation, Attenuation::Polynomial { .. }) && l.kind == LightKind::Point));
        assert!(s.lights.iter().any(|l| matches!(l.kind, LightKind::Spot { falloff: SpotFalloff::Smooth, .. })));
        assert!(s.lights.iter().any(|l| matches!(l.kind, LightKind::Spot { falloff: SpotFalloff::Exponent(_), .. })));
        // Front faces are counter-clockwise: each triangle's winding agrees with its vertex normals.
        for t in 0..s.triangle_count() {
            let n: DVec3 = (0..3).map(|k| DVec3::from(s.vertices[s.indices[3 * t + k] as usize].normal.map(f64::from))).sum();
            assert!(winding_normal(&s, t).dot(n) > 0.0, "triangle {t}");
        }
    }
}
