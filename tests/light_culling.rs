//! Tiled light culling must not change the image beyond its documented bound: lights with a KHR range
//! are culled exactly (they contribute 0 beyond it), lights without one beyond the radius where they
//! add under half a quantisation step (0.5/255) per light. Checked against brute force and the f64
//! truth, with point and spot lights of both attenuation forms spread over a plane.

mod common;

use glam::DVec3;
use illume::camera::{look_at, View};
use illume::compare::{compare, max_abs_diff};
use illume::options::{Culling, Specialization};
use illume::reference::{render_truth, Surface};
use illume::scene::builtin::sine_hash;
use illume::scene::{Attenuation, Light, LightKind, Material, SceneBuilder, SpotFalloff};
use illume::{GpuScene, RenderOptions, SpecularModel};

fn scene(lights: usize, with_range: bool) -> (illume::Scene, Surface) {
    let mut b = SceneBuilder::new().ambient(DVec3::splat(0.02));
    let m = b.material(Material {
        name: None,
        ka: DVec3::ONE,
        kd: DVec3::new(0.6, 0.6, 0.6),
        ks: DVec3::splat(0.3),
        shininess: 30.0,
        two_sided: false,
        emissive: DVec3::ZERO,
        inputs: Default::default(),
    });
    let (origin, a, bb) = (DVec3::new(-10.0, -10.0, 0.0), DVec3::new(20.0, 0.0, 0.0), DVec3::new(0.0, 20.0, 0.0));
    b.quad(origin, a, bb, m);
    // A deterministic spread: a jittered grid of small lights 0.3–0.8 above the plane.
    let side = (lights as f64).sqrt().ceil() as usize;
    for i in 0..lights {
        let (gx, gy) = ((i % side) as f64, (i / side) as f64);
        let h = |k: f64| sine_hash(i as f64, k).fract().abs();
        let p =
            DVec3::new(-9.5 + 19.0 * (gx + h(1.0)) / side as f64, -9.5 + 19.0 * (gy + h(2.0)) / side as f64, 0.3 + 0.5 * h(3.0));
        let attenuation = match (with_range, i % 2) {
            (true, _) => Attenuation::Khr { range: Some(1.5) },
            (false, 0) => Attenuation::Khr { range: None },
            (false, _) => Attenuation::Polynomial { kc: 1.0, kl: 0.5, kq: 4.0 },
        };
        let kind = if i % 3 == 0 {
            LightKind::Spot { inner_cone: 0.3, outer_cone: 0.7, falloff: SpotFalloff::Smooth }
        } else {
            LightKind::Point
        };
        let color = DVec3::new(0.5 + 0.5 * h(4.0), 0.5 + 0.5 * h(5.0), 0.5 + 0.5 * h(6.0));
        b.light(Light {
            name: None,
            kind,
            position: p,
            direction: DVec3::new(h(7.0) - 0.5, h(8.0) - 0.5, -1.0).normalize(),
            intensity: color * 0.05,
            attenuation,
        });
    }
    (b.build().unwrap(), Surface::Quad { origin, a, b: bb, material: m })
}

/// Looking down at the plane from one side, over most of the lights.
fn view(w: u32, h: u32) -> View {
    View::new(&look_at(DVec3::new(0.0, -9.0, 7.0), DVec3::new(0.0, -1.0, 0.0), DVec3::Z, 1.0, 0.1), w, h)
}

#[test]
fn culling_matches_brute_force_and_the_truth() {
    let ctx = common::gpu::real_context();
    let (w, h) = (256, 192);
    let view = view(w, h);
    for (lights, with_range) in [(300, true), (300, false)] {
        let (scene, surface) = scene(lights, with_range);
        let gpu = GpuScene::new(&ctx, &scene).unwrap();
        let render = |culling| {
            ctx.render(
                &scene,
                &gpu,
                &view,
                &RenderOptions { culling: if culling { Culling::TilePass } else { Culling::Off }, ..Default::default() },
            )
            .unwrap()
        };
        let (culled, brute) = (render(true), render(false));
        common::gpu::assert_clean(&ctx, "culling");
        let max_diff = max_abs_diff(&culled.pixels, &brute.pixels, 3);
        let truth = render_truth(&scene, &[surface], &view, SpecularModel::BlinnPhong);
        let stats = compare(&culled.pixels, &truth, scene.background);
        println!("{lights} lights, range {with_range}: culled vs brute max {max_diff:.2e}; culled vs truth max {:.4}, within 2/255 {:.3} %; lighting ms culled {:?} brute {:?}", stats.max, 100.0 * stats.within_2_255, culled.passes.iter().map(|p| (p.name, p.ms)).collect::<Vec<_>>(), brute.passes.iter().map(|p| (p.name, p.ms)).collect::<Vec<_>>());
        if with_range {
            assert!(max_diff < 1e-5, "range-limited lights must cull exactly, differ by {max_diff}");
        } else {
            // Each culled light adds < 0.5/255 where it is culled; few lights overlap that far out.
            assert!(max_diff < 2.0 / 255.0, "culling changed a pixel by {max_diff}");
        }
        assert!(stats.within_2_255 >= 0.999, "culled image vs truth: {:.3} % within 2/255", 100.0 * stats.within_2_255);
    }
}

#[test]
fn the_unrolled_loop_for_few_lights_matches_the_general_loop_and_the_truth() {
    // 1 to 8 lights take a pipeline specialised to the count (unrolled, lights from a uniform
    // buffer); `specialize: false` takes the general loop over the storage buffer. Same equation,
    // same order of summation: the images agree to f32 rounding, and both match the f64 truth.
    let ctx = common::gpu::real_context();
    let (w, h) = (128, 96);
    let view = view(w, h);
    for (lights, with_range) in [(1, false), (3, true), (8, false), (9, false)] {
        let (scene, surface) = scene(lights, with_range);
        let gpu = GpuScene::new(&ctx, &scene).unwrap();
        let render = |specialize| {
            ctx.render(
                &scene,
                &gpu,
                &view,
                &RenderOptions {
                    specialization: if specialize { Specialization::ALL } else { Specialization::NONE },
                    ..Default::default()
                },
            )
            .unwrap()
        };
        let (unrolled, general) = (render(true), render(false));
        common::gpu::assert_clean(&ctx, "unrolled light loop");
        let max_diff = max_abs_diff(&unrolled.pixels, &general.pixels, 3);
        let truth = render_truth(&scene, &[surface], &view, SpecularModel::BlinnPhong);
        let stats = compare(&unrolled.pixels, &truth, scene.background);
        println!("{lights} lights: unrolled vs general max {max_diff:.2e}; vs truth max {:.2e}", stats.max);
        assert!(max_diff < 1e-5, "{lights} lights: the unrolled loop differs from the general one by {max_diff}");
        assert!(stats.within_2_255 >= 0.999, "{lights} lights vs truth: {:.3} % within 2/255", 100.0 * stats.within_2_255);
    }
}

/// Every kind at once: two dim directional lights, point lights, and spot lights of both falloffs,
/// all with a KHR range `range` (so that culling is exact).
fn mixed_scene(lights: usize, range: f64, intensity: f64) -> (illume::Scene, Surface) {
    let (mut scene, surface) = scene(0, true);
    for d in [DVec3::new(0.3, 0.2, -1.0), DVec3::new(-0.5, 0.1, -0.8)] {
        scene.lights.push(Light {
            name: None,
            kind: LightKind::Directional,
            position: DVec3::ZERO,
            direction: d.normalize(),
            intensity: DVec3::splat(0.05),
            attenuation: Attenuation::Khr { range: None },
        });
    }
    let side = (lights as f64).sqrt().ceil() as usize;
    for i in 0..lights {
        let (gx, gy) = ((i % side) as f64, (i / side) as f64);
        let h = |k: f64| ((i as f64 * 7.31 + k * 91.7).sin() * 43758.5453).fract().abs();
        let position =
            DVec3::new(-9.5 + 19.0 * (gx + h(1.0)) / side as f64, -9.5 + 19.0 * (gy + h(2.0)) / side as f64, 0.3 + 0.5 * h(3.0));
        let kind = match i % 4 {
            0 => LightKind::Spot { inner_cone: 0.2, outer_cone: 0.8, falloff: SpotFalloff::Exponent(6.0) },
            2 => LightKind::Spot { inner_cone: 0.3, outer_cone: 0.7, falloff: SpotFalloff::Smooth },
            _ => LightKind::Point,
        };
        let direction = DVec3::new(h(7.0) - 0.5, h(8.0) - 0.5, -1.0).normalize();
        scene.lights.push(Light {
            name: None,
            kind,
            position,
            direction,
            intensity: DVec3::new(0.5 + 0.5 * h(4.0), 0.5, 0.5 + 0.5 * h(6.0)) * intensity,
            attenuation: Attenuation::Khr { range: Some(range) },
        });
    }
    (scene, surface)
}

#[test]
fn per_kind_loops_and_a_full_tile_array_match_brute_force_and_the_truth() {
    // The lighting pass loops over directional lights, a tile's point list and its spot list separately,
    // each with only its kind's code (SCENE_HAS_* specialised from the scene); a tile whose lists
    // together pass 1024 lights loops over every light of each kind instead. Both must give brute
    // force's image, to the culling bound, and the f64 truth's. 500 dim lights of long range
    // are culled at the radius where they add under (0.5/255)/n each, not at their range.
    let ctx = common::gpu::real_context();
    let (w, h) = (96, 72);
    let view = view(w, h);
    for (lights, range, intensity) in [(40, 2.5, 0.05), (500, 60.0, 2e-3), (1100, 60.0, 2e-4)] {
        let (scene, surface) = mixed_scene(lights, range, intensity);
        let gpu = GpuScene::new(&ctx, &scene).unwrap();
        let render = |culling, specialization| {
            ctx.render(&scene, &gpu, &view, &RenderOptions { culling, specialization, ..Default::default() }).unwrap()
        };
        let culled = render(Culling::TilePass, Specialization::ALL);
        common::gpu::assert_clean(&ctx, "per-kind light loops");
        let truth = render_truth(&scene, &[surface], &view, SpecularModel::BlinnPhong);
        let stats = compare(&culled.pixels, &truth, scene.background);
        // Brute force evaluates every light; culling drops less than 0.5/255 per pixel in all
        // (gpu::lights::lights_for_view). The unspecialised pipeline culls the same lists.
        // The lists built in shared memory hold the same lights (in another order within a kind).
        for (name, other, bound) in [
            ("brute force", render(Culling::Off, Specialization::ALL), 0.5 / 255.0),
            ("culled, unspecialised", render(Culling::TilePass, Specialization::NONE), 1e-6),
            ("culled in-pass", render(Culling::InPass, Specialization::ALL), 1e-6),
        ] {
            let max_diff = max_abs_diff(&culled.pixels, &other.pixels, 3);
            println!("{lights} lights: culled vs {name} max {max_diff:.2e}; vs truth max {:.2e}", stats.max);
            assert!(max_diff < bound, "{lights} lights: culled differs from {name} by {max_diff}");
        }
        assert!(
            stats.max > 0.0 && stats.within_2_255 >= 0.999,
            "{lights} lights vs truth: {:.3} % within 2/255",
            100.0 * stats.within_2_255
        );
        common::gpu::assert_clean(&ctx, "brute force, unspecialised and in-pass renders");
    }
}
