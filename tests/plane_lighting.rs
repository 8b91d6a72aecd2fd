//! The GPU image against the exact answer: planes seen through perspective and orthographic cameras,
//! lit by every light kind, both spot models, both attenuation forms and both specular models, with
//! ambient. The truth is the f64 ray caster (exact ray–plane hit and normal per pixel centre).
//! Requirement: |GPU − truth| ≤ 2/255 (linear, every channel) on ≥ 99.9 % of pixels.

mod common;

use glam::DVec3;
use illume::camera::{camera_to_world, look_at, View};
use illume::compare::compare_whole;
use illume::gbuffer_layout::{GBufferLayout, NormalEncoding, PositionEncoding};
use illume::reference::{render_truth, Surface};
use illume::scene::{Attenuation, Camera, Light, LightKind, Material, Projection, SceneBuilder, SpotFalloff};
use illume::{GpuScene, RenderOptions, SpecularModel};

const W: u32 = 240;
const H: u32 = 160;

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

fn light(kind: LightKind, position: DVec3, target: DVec3, intensity: f64, attenuation: Attenuation) -> Light {
    Light {
        name: None,
        kind,
        position,
        direction: (target - position).normalize(),
        intensity: DVec3::new(1.0, 0.95, 0.9) * intensity,
        attenuation,
    }
}

/// Every light case: (name, light). The plane is z = 0 over [-4, 4]², facing +Z.
fn light_cases() -> Vec<(&'static str, Light)> {
    let p = DVec3::new(0.8, -0.5, 1.5);
    let spot = |falloff| LightKind::Spot { inner_cone: 0.25, outer_cone: 0.6, falloff };
    vec![
        (
            "point, KHR attenuation with range",
            light(LightKind::Point, p, DVec3::ZERO, 2.0, Attenuation::Khr { range: Some(4.0) }),
        ),
        ("point, KHR attenuation without range", light(LightKind::Point, p, DVec3::ZERO, 1.5, Attenuation::Khr { range: None })),
        (
            "point, polynomial attenuation",
            light(LightKind::Point, p, DVec3::ZERO, 1.0, Attenuation::Polynomial { kc: 0.5, kl: 0.3, kq: 0.2 }),
        ),
        (
            "spot, KHR smooth falloff",
            light(
                spot(SpotFalloff::Smooth),
                DVec3::new(-0.5, 0.5, 2.0),
                DVec3::new(0.2, -0.2, 0.0),
                3.0,
                Attenuation::Khr { range: Some(8.0) },
            ),
        ),
        (
            "spot, exponent falloff",
            light(
                spot(SpotFalloff::Exponent(12.0)),
                DVec3::new(-0.5, 0.5, 2.0),
                DVec3::new(0.2, -0.2, 0.0),
                1.0,
                Attenuation::Polynomial { kc: 1.0, kl: 0.0, kq: 0.0 },
            ),
        ),
        (
            "directional",
            light(LightKind::Directional, DVec3::new(1.0, 1.0, 2.0), DVec3::ZERO, 0.7, Attenuation::Khr { range: None }),
        ),
    ]
}

fn cameras() -> Vec<(&'static str, Camera)> {
    let look = |eye: DVec3| camera_to_world(eye, DVec3::ZERO, DVec3::Z);
    vec![
        ("perspective", look_at(DVec3::new(0.0, -3.0, 2.5), DVec3::ZERO, DVec3::Z, 0.9, 0.1)),
        (
            "perspective, finite far",
            Camera {
                name: None,
                camera_to_world: look(DVec3::new(1.0, -2.0, 3.0)),
                projection: Projection::Perspective { yfov: 1.1, znear: 0.5, zfar: Some(50.0) },
            },
        ),
        (
            "orthographic",
            Camera {
                name: None,
                camera_to_world: look(DVec3::new(0.5, -2.0, 4.0)),
                projection: Projection::Orthographic { ymag: 2.0, znear: 0.1, zfar: 20.0 },
            },
        ),
    ]
}

#[test]
fn planes_match_the_exact_answer_for_every_light_camera_and_specular_model() {
    let ctx = common::gpu::context();
    let mut worst = (0.0f64, 0.0f64);
    let mut report = Vec::new();
    for (light_name, light) in light_cases() {
        let mut b = SceneBuilder::new().ambient(DVec3::new(0.1, 0.1, 0.1)).background(DVec3::new(0.02, 0.03, 0.05));
        let m = b.material(material());
        b.quad(DVec3::new(-4.0, -4.0, 0.0), DVec3::new(8.0, 0.0, 0.0), DVec3::new(0.0, 8.0, 0.0), m);
        b.light(light);
        let scene = b.build().expect("valid scene");
        let surfaces = [Surface::Quad {
            origin: DVec3::new(-4.0, -4.0, 0.0),
            a: DVec3::new(8.0, 0.0, 0.0),
            b: DVec3::new(0.0, 8.0, 0.0),
            material: m,
        }];
        let gpu_scene = GpuScene::new(&ctx, &scene).expect("upload");
        for (camera_name, camera) in cameras() {
            for (specular, layout) in [
                (SpecularModel::BlinnPhong, GBufferLayout::default()),
                (SpecularModel::Phong, GBufferLayout::default()),
                // The smallest layout: positions rebuilt from view depth, octahedral normals.
                (SpecularModel::BlinnPhong, GBufferLayout { position: PositionEncoding::Depth, normal: NormalEncoding::Oct16 }),
            ] {
                let view = View::new(&camera, W, H);
                let options = RenderOptions { specular, layout, ..Default::default() };
                let image = ctx.render(&scene, &gpu_scene, &view, &options).expect("render");
                common::gpu::assert_clean(&ctx, "plane render");
                let truth = render_truth(&scene, &surfaces, &view, specular);
                let covered = truth.pixels.iter().filter(|p| p.is_some()).count();
                assert!(covered > (W * H) as usize / 4, "{light_name} / {camera_name}: the plane covers only {covered} pixels");
                let s = compare_whole(&image.pixels, &truth, scene.background);
                report.push(format!(
                    "{light_name:40} {camera_name:24} {specular:?} {:?}/{:?}: max {:.2e}, p99.9 {:.2e}, within 2/255 {:.4} %",
                    layout.position,
                    layout.normal,
                    s.max,
                    s.p999,
                    100.0 * s.within_2_255
                ));
                worst = (worst.0.max(s.max), worst.1.max(s.p999));
                assert!(s.within_2_255 >= 0.999, "{light_name} / {camera_name} / {specular:?} / {layout:?}: only {:.3} % of pixels within 2/255 (max error {:.4})", 100.0 * s.within_2_255, s.max);
            }
        }
    }
    println!("{}", report.join("\n"));
    println!(
        "worst over all cases: max {:.3e} ({:.2}/255), p99.9 {:.3e} ({:.5}/255)",
        worst.0,
        worst.0 * 255.0,
        worst.1,
        worst.1 * 255.0
    );
}
