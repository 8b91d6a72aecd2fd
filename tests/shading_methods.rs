//! The three shading methods (and the forward baseline) on cases where each is exact: a plane lit by a
//! directional light with no specular term has one colour everywhere, so flat, Gouraud, Phong and
//! forward must all match the f64 truth; with a point light and a highlight, only Phong and forward
//! stay exact, and the test measures how far flat and Gouraud are off.

mod common;

use glam::DVec3;
use illume::camera::{look_at, View};
use illume::compare::{compare_whole, covered_errors};
use illume::options::{Shading, ShadingMethod};
use illume::reference::{render_truth, Surface};
use illume::scene::{Attenuation, Camera, Light, LightKind, Material, SceneBuilder};
use illume::{GpuScene, RenderOptions, SpecularModel};

const W: u32 = 160;
const H: u32 = 120;
const METHODS: [ShadingMethod; 4] = [ShadingMethod::Flat, ShadingMethod::Gouraud, ShadingMethod::Phong, ShadingMethod::Forward];

fn camera() -> Camera {
    look_at(DVec3::new(0.0, -2.5, 3.0), DVec3::ZERO, DVec3::Z, 0.9, 0.1)
}

fn plane_scene(light: Light, ks: f64) -> (illume::Scene, Surface) {
    let mut b = SceneBuilder::new().ambient(DVec3::splat(0.1)).background(DVec3::new(0.0, 0.0, 0.1));
    let m = b.material(Material {
        name: None,
        ka: DVec3::splat(0.5),
        kd: DVec3::new(0.7, 0.6, 0.5),
        ks: DVec3::splat(ks),
        shininess: 40.0,
        two_sided: false,
        emissive: DVec3::ZERO,
        inputs: Default::default(),
    });
    let (origin, a, bb) = (DVec3::new(-3.0, -3.0, 0.0), DVec3::new(6.0, 0.0, 0.0), DVec3::new(0.0, 6.0, 0.0));
    b.quad(origin, a, bb, m);
    b.light(light);
    (b.build().unwrap(), Surface::Quad { origin, a, b: bb, material: m })
}

#[test]
fn every_method_is_exact_for_a_diffuse_plane_under_a_directional_light() {
    let ctx = common::gpu::context();
    let light = Light {
        name: None,
        kind: LightKind::Directional,
        position: DVec3::ZERO,
        direction: DVec3::new(0.3, 0.4, -1.0).normalize(),
        intensity: DVec3::splat(0.8),
        attenuation: Attenuation::Khr { range: None },
    };
    let (scene, surface) = plane_scene(light, 0.0);
    let gpu = GpuScene::new(&ctx, &scene).unwrap();
    let view = View::new(&camera(), W, H);
    for specular in [SpecularModel::BlinnPhong, SpecularModel::Phong] {
        let truth = render_truth(&scene, &[surface], &view, specular);
        for shading in METHODS {
            let out = ctx
                .render(&scene, &gpu, &view, &RenderOptions { specular, shading: Shading::All(shading), ..Default::default() })
                .unwrap();
            common::gpu::assert_clean(&ctx, "shading methods");
            let s = compare_whole(&out.pixels, &truth, scene.background);
            let (within, max) = (s.within_2_255, s.max);
            println!("{shading:?} {specular:?}: within 2/255 {:.3} %, max {max:.4}", 100.0 * within);
            assert!(within >= 0.999, "{shading:?}/{specular:?}: {:.3} % within 2/255", 100.0 * within);
        }
    }
}

#[test]
fn only_per_pixel_methods_keep_a_highlight_inside_a_large_triangle() {
    let ctx = common::gpu::context();
    let light = Light {
        name: None,
        kind: LightKind::Point,
        position: DVec3::new(0.0, -0.5, 1.5),
        direction: DVec3::NEG_Z,
        intensity: DVec3::splat(1.5),
        attenuation: Attenuation::Polynomial { kc: 1.0, kl: 0.0, kq: 0.0 },
    };
    let (scene, surface) = plane_scene(light, 0.6);
    let gpu = GpuScene::new(&ctx, &scene).unwrap();
    let view = View::new(&camera(), W, H);
    let truth = render_truth(&scene, &[surface], &view, SpecularModel::BlinnPhong);
    let peak = truth.pixels.iter().flatten().map(|c| c.x).fold(0.0, f64::max);
    for shading in METHODS {
        let out =
            ctx.render(&scene, &gpu, &view, &RenderOptions { shading: Shading::All(shading), ..Default::default() }).unwrap();
        common::gpu::assert_clean(&ctx, "highlight");
        let s = compare_whole(&out.pixels, &truth, scene.background);
        let (within, max) = (s.within_2_255, s.max);
        let gpu_peak = out.pixels.iter().map(|p| p[0] as f64).fold(0.0, f64::max);
        println!("{shading:?}: within 2/255 {:.2} %, max error {max:.4}, peak {gpu_peak:.4} of {peak:.4}", 100.0 * within);
        match shading {
            ShadingMethod::Phong | ShadingMethod::Forward => assert!(within >= 0.999 && (gpu_peak - peak).abs() < 2.0 / 255.0),
            // Two triangles, vertices far from the highlight: Gouraud and flat lose most of the peak.
            _ => assert!(gpu_peak < 0.7 * peak, "{shading:?} kept {gpu_peak} of a {peak} peak"),
        }
    }
}

/// Phong interpolation on a tessellated sphere converges to the smooth sphere's exact image: the
/// error shrinks as tessellation grows, and at the finest level it is below 1/255 on ≥ 99 % of the
/// pixels the sphere covers.
#[test]
fn phong_on_a_sphere_converges_to_the_analytic_truth() {
    let ctx = common::gpu::context();
    let view = View::new(&look_at(DVec3::new(0.0, 0.0, 4.0), DVec3::ZERO, DVec3::Y, 0.7, 0.1), 200, 200);
    let mut fractions = Vec::new();
    for segments in [8, 16, 32, 64, 128, 256] {
        let mut b = SceneBuilder::new().ambient(DVec3::splat(0.05));
        let m = b.material(Material {
            name: None,
            ka: DVec3::splat(1.0),
            kd: DVec3::new(0.6, 0.4, 0.3),
            ks: DVec3::splat(0.5),
            shininess: 60.0,
            two_sided: false,
            emissive: DVec3::ZERO,
            inputs: Default::default(),
        });
        let surface = illume::scene::builtin::uv_sphere(&mut b, DVec3::ZERO, 1.0, segments, m);
        b.light(Light {
            name: None,
            kind: LightKind::Point,
            position: DVec3::new(2.0, 2.0, 3.0),
            direction: DVec3::NEG_Z,
            intensity: DVec3::splat(12.0),
            attenuation: Attenuation::Khr { range: None },
        });
        let scene = b.build().unwrap();
        let gpu = GpuScene::new(&ctx, &scene).unwrap();
        let out = ctx.render(&scene, &gpu, &view, &RenderOptions::default()).unwrap();
        common::gpu::assert_clean(&ctx, "sphere convergence");
        let truth = render_truth(&scene, &[surface], &view, SpecularModel::BlinnPhong);
        let errs = covered_errors(&out.pixels, &truth);
        let within = errs.iter().filter(|&&e| e < 1.0 / 255.0).count() as f64 / errs.len() as f64;
        let rmse = (errs.iter().map(|e| e * e).sum::<f64>() / errs.len() as f64).sqrt();
        println!("{segments:4} segments: RMSE {rmse:.5}, within 1/255 {:.2} % of {} covered pixels", 100.0 * within, errs.len());
        fractions.push((segments, rmse, within));
    }
    for w in fractions.windows(2) {
        assert!(w[1].1 <= w[0].1 * 1.05, "RMSE did not shrink from {} to {} segments: {:?}", w[0].0, w[1].0, fractions);
    }
    let finest = fractions.last().unwrap();
    assert!(finest.2 >= 0.99, "at {} segments only {:.2} % within 1/255", finest.0, 100.0 * finest.2);
}
