//! Lights, ambient, background and camera changed without editing the scene ([`SceneOverrides`]):
//! the default rig where a scene has no lights, each light source, an added light against the f64
//! truth, and camera overrides against the same camera written into a glTF file.

mod common;
#[path = "common/gltf_writer.rs"]
mod gltf_writer;

use glam::{DMat3, DQuat, DVec3};
use gltf_writer::{Container, GltfWriter};
use illume::camera::{camera_to_world, look_at, View};
use illume::compare::{compare_whole, max_abs_diff};
use illume::reference::{render_truth, Surface};
use illume::scene::builtin::{directional_light, point_light, NO_FALLOFF};
use illume::scene::overrides::{default_rig, CameraOverride, LightSource, SceneOverrides, RIG_AMBIENT};
use illume::scene::{Material, Projection, Scene, SceneBuilder};
use illume::{Context, GpuScene, RenderOptions, SpecularModel};
use serde_json::json;

const W: u32 = 160;
const H: u32 = 120;

fn material() -> Material {
    Material {
        name: None,
        ka: DVec3::new(0.3, 0.3, 0.35),
        kd: DVec3::new(0.6, 0.5, 0.4),
        ks: DVec3::splat(0.4),
        shininess: 24.0,
        two_sided: false,
        emissive: DVec3::ZERO,
        inputs: Default::default(),
    }
}

/// The plane z = 0 over [-4, 4]² facing +Z, with `lights`, ambient 0.1 and a dark background; its
/// exact surface; a camera that sees only the plane (it fills the view).
fn plane(lights: &[illume::scene::Light]) -> (Scene, Vec<Surface>, View) {
    let mut b = SceneBuilder::new().ambient(DVec3::splat(0.1)).background(DVec3::new(0.02, 0.03, 0.05));
    let m = b.material(material());
    let (origin, a, c) = (DVec3::new(-4.0, -4.0, 0.0), DVec3::new(8.0, 0.0, 0.0), DVec3::new(0.0, 8.0, 0.0));
    b.quad(origin, a, c, m);
    for l in lights {
        b.light(l.clone());
    }
    let view = View::new(&look_at(DVec3::new(0.0, -1.5, 2.0), DVec3::ZERO, DVec3::Z, 0.9, 0.1), W, H);
    (b.build().expect("valid scene"), vec![Surface::Quad { origin, a, b: c, material: m }], view)
}

fn render(ctx: &Context, scene: &Scene, view: &View) -> Vec<[f32; 4]> {
    let gpu = GpuScene::new(ctx, scene).expect("upload");
    let image = ctx.render(scene, &gpu, view, &RenderOptions::default()).expect("render");
    common::gpu::assert_clean(ctx, "render");
    image.pixels
}

fn overrides(lights: Option<LightSource>) -> SceneOverrides {
    SceneOverrides { lights, ..Default::default() }
}

#[test]
fn a_scene_without_lights_gets_the_default_rig_and_says_so() {
    let (scene, surfaces, view) = plane(&[]);
    let o = SceneOverrides::default().apply(scene.clone(), view.clone()).expect("apply");
    assert_eq!(o.notices.len(), 1, "{:?}", o.notices);
    assert!(o.notices[0].contains("no lights") && o.notices[0].contains("default rig"), "{}", o.notices[0]);
    assert_eq!(o.scene.lights, default_rig(&view.camera_to_world).to_vec());
    assert_eq!(o.scene.ambient, scene.ambient + DVec3::splat(RIG_AMBIENT));
    // The rig is fixed to the camera: its key travels away from the viewer, into the view.
    let forward = -view.camera_to_world.z_axis.truncate();
    assert!(o.scene.lights.iter().all(|l| l.direction.dot(forward) > 0.3), "{:?}", o.scene.lights);
    // Lit, and as the truth says.
    let ctx = common::gpu::context();
    let pixels = render(&ctx, &o.scene, &o.view);
    let s = compare_whole(&pixels, &render_truth(&o.scene, &surfaces, &o.view, SpecularModel::BlinnPhong), o.scene.background);
    assert!(s.within_2_255 >= 0.999, "default rig: {:.3} % within 2/255, max {:.4}", 100.0 * s.within_2_255, s.max);
    let unlit = 0.1 * 0.35;
    let lit = pixels.iter().filter(|p| p[2] > unlit as f32 + 0.1).count();
    assert!(lit > pixels.len() / 2, "only {lit} of {} pixels are lit beyond the ambient term", pixels.len());
    // A scene with a light, or with an added light, gets no rig and no notice.
    let (lit_scene, _, _) = plane(&[directional_light(DVec3::new(0.0, 0.0, -1.0), 0.5)]);
    let o = SceneOverrides::default().apply(lit_scene.clone(), view.clone()).expect("apply");
    assert!(o.notices.is_empty() && o.scene.lights == lit_scene.lights && o.scene.ambient == lit_scene.ambient);
    let added = SceneOverrides { extra_lights: vec!["directional,dir=0,0,-1".parse().unwrap()], ..Default::default() };
    let o = added.apply(scene, view).expect("apply");
    assert!(o.notices.is_empty() && o.scene.lights.len() == 1, "{:?}", o.scene.lights);
}

#[test]
fn each_light_source_lights_the_scene_differently() {
    let ctx = common::gpu::context();
    let key = point_light(DVec3::new(1.5, -1.0, 2.0), 1.2, NO_FALLOFF);
    let (scene, _, view) = plane(std::slice::from_ref(&key));
    let mut images = Vec::new();
    for source in [None, Some(LightSource::Scene), Some(LightSource::Default), Some(LightSource::Both), Some(LightSource::None)] {
        let o = overrides(source).apply(scene.clone(), view.clone()).expect("apply");
        assert!(o.notices.is_empty(), "{source:?}: {:?}", o.notices);
        let expected = match source {
            None | Some(LightSource::Scene) => vec![key.clone()],
            Some(LightSource::Default) => default_rig(&view.camera_to_world).to_vec(),
            Some(LightSource::Both) => [vec![key.clone()], default_rig(&view.camera_to_world).to_vec()].concat(),
            Some(LightSource::None) => vec![],
        };
        assert_eq!(o.scene.lights, expected, "{source:?}");
        images.push((source, render(&ctx, &o.scene, &o.view)));
    }
    // Unset and `scene` are the same render; every other pair differs by more than rounding.
    assert_eq!(max_abs_diff(&images[0].1, &images[1].1, 4), 0.0);
    for i in 1..images.len() {
        for j in i + 1..images.len() {
            let d = max_abs_diff(&images[i].1, &images[j].1, 3);
            assert!(d > 0.05, "{:?} and {:?} differ by only {d}", images[i].0, images[j].0);
        }
    }
    // `none`: ambient only, ka·Ia on the plane everywhere (it fills the view).
    let ambient = (material().ka * 0.1).as_vec3();
    for p in &images[4].1 {
        assert!((p[0] - ambient.x).abs() < 1e-6 && (p[2] - ambient.z).abs() < 1e-6, "{p:?} vs {ambient}");
    }
    // `both` = `scene` + `default` − the ambient the rig did not add to `scene` (linear, no clamp yet).
    let (scene_img, default_img, both_img) = (&images[1].1, &images[2].1, &images[3].1);
    let ka_ia = (material().ka * 0.1).as_vec3().to_array();
    let worst = (0..both_img.len())
        .map(|i| (0..3).map(|c| (both_img[i][c] - (scene_img[i][c] + default_img[i][c] - ka_ia[c])).abs()).fold(0.0, f32::max))
        .fold(0.0, f32::max);
    assert!(worst < 1e-5, "both ≠ scene + default − ambient: {worst}");
}

#[test]
fn ambient_and_background_override_the_scene() {
    let ctx = common::gpu::context();
    let (mut scene, _, view) = plane(&[]);
    // Half the view is sky: the plane seen from above its edge.
    scene.lights.clear();
    let view =
        View::new(&look_at(DVec3::new(0.0, -6.0, 1.0), DVec3::new(0.0, 0.0, 1.0), DVec3::Z, 0.9, 0.1), view.width, view.height);
    let o = SceneOverrides {
        lights: Some(LightSource::None),
        ambient: Some([0.5, 1.0, 2.0]),
        background: Some([0.25, 0.5, 0.75]),
        ..Default::default()
    };
    let o = o.apply(scene, view).expect("apply");
    let pixels = render(&ctx, &o.scene, &o.view);
    let ka = material().ka.as_vec3();
    let (mut sky, mut ground) = (0, 0);
    for p in &pixels {
        if p[..3] == [0.25, 0.5, 0.75] {
            sky += 1;
        } else if (p[0] - 0.5 * ka.x).abs() < 1e-6 && (p[1] - ka.y).abs() < 1e-6 && (p[2] - 2.0 * ka.z).abs() < 1e-6 {
            ground += 1;
        }
    }
    assert!(sky > 1000 && ground > 1000 && sky + ground == pixels.len(), "sky {sky}, ground {ground} of {}", pixels.len());
}

#[test]
fn an_added_directional_light_matches_the_truth() {
    let ctx = common::gpu::context();
    let (scene, surfaces, view) = plane(&[]);
    for (spec, light) in [
        ("directional,dir=1,1,-2,intensity=0.7,color=1,0.95,0.9", {
            let mut l = directional_light(DVec3::new(1.0, 1.0, -2.0), 0.7);
            l.intensity = DVec3::new(1.0, 0.95, 0.9) * 0.7;
            l
        }),
        ("directional, dir=-0.5,0.2,-1, intensity=1.5", directional_light(DVec3::new(-0.5, 0.2, -1.0), 1.5)),
    ] {
        let o =
            SceneOverrides { lights: Some(LightSource::None), extra_lights: vec![spec.parse().unwrap()], ..Default::default() };
        let o = o.apply(scene.clone(), view.clone()).expect("apply");
        let pixels = render(&ctx, &o.scene, &o.view);
        // The truth is of the light built by hand, not of what the spec parsed into.
        let (truth_scene, _, _) = plane(std::slice::from_ref(&light));
        let truth = render_truth(&truth_scene, &surfaces, &view, SpecularModel::BlinnPhong);
        let s = compare_whole(&pixels, &truth, scene.background);
        println!("{spec}: max {:.2e}, p99.9 {:.2e}, within 2/255 {:.4} %", s.max, s.p999, 100.0 * s.within_2_255);
        assert!(s.within_2_255 >= 0.999, "{spec}: only {:.3} % within 2/255 (max {:.4})", 100.0 * s.within_2_255, s.max);
        assert!(s.p999 < 1e-4, "{spec}: p99.9 {:.2e}", s.p999);
    }
}

/// A ground quad at y = 0 over [-2, 2]² facing +Y, with a point light, and `camera` (a JSON node
/// property set) if any.
fn gltf_scene(dir: &std::path::Path, stem: &str, camera: Option<(DVec3, DQuat, f64, f64)>) -> std::path::PathBuf {
    let mut g = GltfWriter::new();
    let positions = [[-2.0, 0.0, 2.0], [2.0, 0.0, 2.0], [2.0, 0.0, -2.0], [-2.0, 0.0, -2.0]];
    let primitive = g.primitive(&positions, Some(&[[0.0, 1.0, 0.0]; 4]), Some(&[0, 1, 2, 0, 2, 3]));
    let mesh = g.mesh(vec![primitive]);
    g.root(json!({"mesh": mesh}));
    let light = g.light(json!({"type": "point", "intensity": 6.0}));
    g.root(json!({"translation": [0.5, 1.5, 0.5], "extensions": {"KHR_lights_punctual": {"light": light}}}));
    if let Some((eye, rotation, yfov, znear)) = camera {
        g.push("cameras", json!({"type": "perspective", "perspective": {"yfov": yfov, "znear": znear}}));
        g.root(json!({"camera": 0, "translation": eye.to_array(), "rotation": rotation.to_array()}));
    }
    g.write(dir, stem, Container::Embedded)
}

#[test]
fn camera_overrides_match_the_same_camera_in_a_gltf_file() {
    let ctx = common::gpu::context();
    let dir = tempfile::tempdir().unwrap();
    let (eye, target) = (DVec3::new(1.5, 2.0, 4.0), DVec3::new(0.2, 0.0, -0.3));
    let rotation = DQuat::from_mat3(&DMat3::from_mat4(camera_to_world(eye, target, DVec3::Y)));
    let yfov: f64 = 0.7;
    // The near plane the override sets for a moved camera: half the distance to the scene's box
    // (the eye is 2 above the quad's plane and 2 beyond its edge at z = 2).
    let with_camera = gltf_scene(dir.path(), "with_camera", Some((eye, rotation, yfov, 0.5 * 8f64.sqrt())));
    let without = gltf_scene(dir.path(), "without", None);
    let load = |path: &std::path::Path| {
        let scene = illume::scene::load(path).expect("load");
        let camera = illume::choose_camera(&scene, None).expect("camera");
        (scene.clone(), View::new(&camera, W, H))
    };
    let (scene, view) = load(&with_camera);
    let expected = render(&ctx, &scene, &view);
    let (scene, base) = load(&without);
    let flags = [
        CameraOverride {
            eye: Some(eye.to_array()),
            target: Some(target.to_array()),
            yfov: Some(yfov.to_degrees()),
            ..Default::default()
        },
        CameraOverride {
            eye: Some(eye.to_array()),
            target: Some(target.to_array()),
            up: Some([0.0, 1.0, 0.0]),
            yfov: Some(yfov.to_degrees()),
            ..Default::default()
        },
        CameraOverride {
            look_at: Some(format!("{},{},{}:{},{},{}", eye.x, eye.y, eye.z, target.x, target.y, target.z).parse().unwrap()),
            yfov: Some(yfov.to_degrees()),
            ..Default::default()
        },
    ];
    for camera in flags {
        let o =
            SceneOverrides { camera: camera.clone(), ..Default::default() }.apply(scene.clone(), base.clone()).expect("apply");
        assert!(
            o.view.camera_to_world.abs_diff_eq(view.camera_to_world, 1e-6),
            "{camera:?}: {} vs {}",
            o.view.camera_to_world,
            view.camera_to_world
        );
        let (
            Projection::Perspective { yfov: a, znear: n, zfar: None },
            Projection::Perspective { yfov: b, znear: m, zfar: None },
        ) = (o.view.projection, view.projection)
        else {
            panic!("{camera:?}: {:?} vs {:?}", o.view.projection, view.projection)
        };
        // The file's values are f32.
        assert!((a - b).abs() < 1e-7 && (n - m).abs() < 1e-6, "{camera:?}: yfov {a} vs {b}, znear {n} vs {m}");
        let got = render(&ctx, &o.scene, &o.view);
        // The file's camera went through f32 (rotation, translation): allow rounding, and a few
        // edge pixels that the two sub-ulp different cameras cover differently.
        let off = got
            .iter()
            .zip(&expected)
            .filter(|(a, b)| (0..3).any(|c| (a[c] - b[c]).abs() > 1.0 / 255.0 || !a[c].is_finite()))
            .count();
        assert!(off <= (W * H) as usize / 1000, "{camera:?}: {off} pixels differ by more than 1/255");
        assert!(max_abs_diff(&got, &expected, 3) < 0.5, "{camera:?}");
    }
}

#[test]
fn bad_overrides_are_one_line_errors() {
    let (scene, _, view) = plane(&[]);
    let cases: Vec<(SceneOverrides, &str)> = vec![
        (SceneOverrides { ambient: Some([0.1, -1.0, 0.1]), ..Default::default() }, "ambient"),
        (SceneOverrides { background: Some([f64::NAN, 0.0, 0.0]), ..Default::default() }, "background"),
        (SceneOverrides { exposure: f64::INFINITY, ..Default::default() }, "exposure"),
        (SceneOverrides { exposure: 100.0, ..Default::default() }, "exposure"),
        (SceneOverrides { camera: CameraOverride { yfov: Some(180.0), ..Default::default() }, ..Default::default() }, "yfov"),
        (SceneOverrides { camera: CameraOverride { yfov: Some(0.0), ..Default::default() }, ..Default::default() }, "yfov"),
        (
            SceneOverrides {
                camera: CameraOverride { eye: Some([0.0, 0.0, 1.0]), target: Some([0.0, 0.0, 1.0]), ..Default::default() },
                ..Default::default()
            },
            "same point",
        ),
        (
            SceneOverrides {
                camera: CameraOverride { eye: Some([0.0, 5.0, 0.0]), target: Some([0.0, 0.0, 0.0]), ..Default::default() },
                ..Default::default()
            },
            "parallel",
        ),
        (
            SceneOverrides {
                camera: CameraOverride {
                    eye: Some([0.0, 5.0, 0.0]),
                    look_at: Some("0,1,5:0,0,0".parse().unwrap()),
                    ..Default::default()
                },
                ..Default::default()
            },
            "contradict",
        ),
    ];
    for (o, word) in cases {
        let e = o.apply(scene.clone(), view.clone()).expect_err(word).to_string();
        assert!(e.contains(word) && !e.contains('\n'), "{word}: {e}");
    }
}
