//! How the lighting pass is dispatched must not change the image:
//! - materials come from a uniform buffer when a scene has at most UNIFORM_MATERIALS of them, from
//!   the storage buffer otherwise (and with `--no-specialize`); so do the lights of the light loops,
//!   at most UNIFORM_LIGHTS;
//! - the 256×4 and 64×4 strips (no culling, few lights) and the 16×16 tiles (tiled culling) light
//!   every pixel once also where the image is not a whole number of workgroups.
//!
//! Each image is checked against the f64 truth and against the other path.

mod common;

use glam::DVec3;
use illume::camera::{look_at, View};
use illume::compare::{compare, max_abs_diff, ErrorStats};
use illume::gpu::interface::{UNIFORM_LIGHTS, UNIFORM_MATERIALS, UNROLLED_MAX_LIGHTS};
use illume::options::{Culling, Specialization};
use illume::passes::lighting::{LightFetch, LightLoop, MaterialFetch, CULL_MIN_LIGHTS};
use illume::reference::{render_truth, Surface, TruthImage};
use illume::scene::builtin::{sine_hash, Builtin};
use illume::scene::{Attenuation, Light, LightKind, Material, SceneBuilder, SpotFalloff};
use illume::{Context, GpuScene, RenderOptions, Scene, SpecularModel};

/// A `side` × `side` grid of quads over [-e, e]², each with its own material, and `lights` point
/// lights with a KHR range (culled exactly) over its middle. From `view`, e = 4 is all in view and
/// e = 40 covers the whole image.
fn grid(side: usize, lights: usize, e: f64) -> (illume::Scene, Vec<Surface>) {
    let mut b = SceneBuilder::new().ambient(DVec3::splat(0.05));
    let h = |i: usize, k: f64| sine_hash(i as f64, k).fract().abs();
    let cell = 2.0 * e / side as f64;
    let mut surfaces = Vec::new();
    for i in 0..side * side {
        let c = DVec3::new(0.2 + 0.8 * h(i, 1.0), 0.2 + 0.8 * h(i, 2.0), 0.2 + 0.8 * h(i, 3.0));
        let material = b.material(Material {
            name: None,
            ka: c,
            kd: c,
            ks: DVec3::splat(0.5 * h(i, 4.0)),
            shininess: 10.0 + 90.0 * h(i, 5.0),
            two_sided: false,
            emissive: DVec3::ZERO,
            inputs: Default::default(),
        });
        let origin = DVec3::new(-e + cell * (i % side) as f64, -e + cell * (i / side) as f64, 0.0);
        let (a, bb) = (DVec3::new(cell, 0.0, 0.0), DVec3::new(0.0, cell, 0.0));
        b.quad(origin, a, bb, material);
        surfaces.push(Surface::Quad { origin, a, b: bb, material });
    }
    for i in 0..lights {
        let position = DVec3::new(-3.8 + 7.6 * h(i, 6.0), -3.8 + 7.6 * h(i, 7.0), 0.4 + 0.6 * h(i, 8.0));
        b.light(Light {
            name: None,
            kind: LightKind::Point,
            position,
            direction: DVec3::NEG_Z,
            intensity: DVec3::splat(if lights == 1 { 10.0 } else { 0.3 }),
            attenuation: Attenuation::Khr { range: Some(if lights == 1 { 40.0 } else { 1.5 }) },
        });
    }
    (b.build().unwrap(), surfaces)
}

/// Looking down at the grid from above: all of it in view, the background around it.
fn view(w: u32, h: u32) -> View {
    View::new(&look_at(DVec3::new(0.0, -1.0, 12.0), DVec3::ZERO, DVec3::Y, 0.9, 0.1), w, h)
}

/// Renders `scene` with `a` and with `b` (validation checked): their largest difference, `a`'s
/// error against the f64 truth, and the truth.
fn render_pair(
    ctx: &Context,
    scene: &Scene,
    surfaces: &[Surface],
    view: &View,
    a: RenderOptions,
    b: RenderOptions,
    what: &str,
) -> (f32, ErrorStats, TruthImage) {
    let gpu = GpuScene::new(ctx, scene).unwrap();
    let (first, second) = (ctx.render(scene, &gpu, view, &a).unwrap(), ctx.render(scene, &gpu, view, &b).unwrap());
    common::gpu::assert_clean(ctx, what);
    let diff = max_abs_diff(&first.pixels, &second.pixels, 4);
    let truth = render_truth(scene, surfaces, view, SpecularModel::BlinnPhong);
    let stats = compare(&first.pixels, &truth, scene.background);
    (diff, stats, truth)
}

#[test]
fn materials_from_the_uniform_and_the_storage_buffer_give_the_same_image() {
    assert_eq!(MaterialFetch::choose(UNIFORM_MATERIALS as usize, true), MaterialFetch::Uniform);
    assert_eq!(MaterialFetch::choose(UNIFORM_MATERIALS as usize + 1, true), MaterialFetch::Storage);
    assert_eq!(MaterialFetch::choose(1, false), MaterialFetch::Storage);
    let ctx = common::gpu::real_context();
    let (w, h) = (128, 96);
    let view = view(w, h);
    // 16² = 256 materials (the uniform buffer's last slot in use), 17² = 289 (the storage buffer);
    // 1 light (the unrolled loop) and 40 (tiled culling).
    for (side, lights) in [(16, 1), (16, 40), (17, 1)] {
        let (scene, surfaces) = grid(side, lights, 4.0);
        let expected = if side == 16 { MaterialFetch::Uniform } else { MaterialFetch::Storage };
        assert_eq!(MaterialFetch::choose(scene.materials.len(), true), expected, "{} materials", scene.materials.len());
        let options = |specialization| RenderOptions { specialization, ..Default::default() };
        let (diff, stats, _) = render_pair(
            &ctx,
            &scene,
            &surfaces,
            &view,
            options(Specialization::ALL),
            options(Specialization::NONE),
            "material fetch",
        );
        println!(
            "{} materials, {lights} lights: specialised vs general max {diff:.2e}; vs truth max {:.2e}, within 2/255 {:.3} %",
            side * side,
            stats.max,
            100.0 * stats.within_2_255
        );
        assert!(
            diff < 1e-5,
            "{} materials, {lights} lights: the specialised pipeline differs from the general one by {diff}",
            side * side
        );
        assert!(
            stats.max > 0.0 && stats.within_2_255 >= 0.999,
            "{} materials vs truth: {:.3} % within 2/255",
            side * side,
            100.0 * stats.within_2_255
        );
    }
}

#[test]
fn lights_from_the_uniform_and_the_storage_buffer_give_the_same_image() {
    assert_eq!(LightFetch::choose(UNIFORM_LIGHTS, true), LightFetch::Uniform);
    assert_eq!(LightFetch::choose(UNIFORM_LIGHTS + 1, true), LightFetch::Storage);
    assert_eq!(LightFetch::choose(1, false), LightFetch::Storage);
    let ctx = common::gpu::real_context();
    let (w, h) = (128, 96);
    let view = view(w, h);
    let storage = Specialization { uniform_lights: false, ..Specialization::ALL };
    // UNIFORM_LIGHTS lights (the uniform buffer's last slot in use) and one more (the storage
    // buffer), each with every light for every pixel and with tiled culling (the tile lists'
    // entries index the uniform buffer).
    for lights in [UNIFORM_LIGHTS as usize, UNIFORM_LIGHTS as usize + 1] {
        let (scene, surfaces) = grid(4, lights, 4.0);
        for culling in [Culling::Off, Culling::TilePass] {
            let options = |specialization| RenderOptions { specialization, culling, ..Default::default() };
            let what = format!("{lights} lights, culling {culling:?}");
            // The same pipeline but for where the loops read the lights: the same arithmetic.
            let (diff, stats, _) =
                render_pair(&ctx, &scene, &surfaces, &view, options(Specialization::ALL), options(storage), &what);
            println!("{what}: uniform vs storage lights max {diff:.2e}; vs truth max {:.2e}", stats.max);
            assert!(diff < 1e-6, "{what}: lights from the uniform buffer change the image by {diff}");
            assert!(
                stats.max > 0.0 && stats.within_2_255 >= 0.999,
                "{what} vs truth: {:.3} % within 2/255",
                100.0 * stats.within_2_255
            );
            let (general, _, _) =
                render_pair(&ctx, &scene, &surfaces, &view, options(Specialization::ALL), options(Specialization::NONE), &what);
            assert!(general < 1e-5, "{what}: the specialised pipeline differs from the general one by {general}");
        }
    }
}

#[test]
fn strips_and_tiles_light_every_pixel_at_sizes_that_are_not_whole_workgroups() {
    let ctx = common::gpu::real_context();
    // The grid covers the image, so the lit rectangle is the whole image. 480 × 102: 1.9 × 25.5 wide
    // strips (256×4; the last strip wastes 32 of 256 columns), 30 × 6.4 tiles; 330 × 290: 5.2 × 72.5
    // narrow strips (64×4: a wide one would waste more than an eighth), 20.6 × 18.1 tiles;
    // 70 × 50: 1.1 × 12.5 narrow strips, 4.4 × 3.1 tiles.
    for (w, h, strip) in [(480, 102, 256), (330, 290, 64), (70, 50, 64)] {
        assert_eq!(LightLoop::All.workgroup(w, &ctx.device.info), (strip, 4), "{w}×{h}");
        assert_eq!(LightLoop::Tiled.workgroup(w, &ctx.device.info), (16, 16));
        let view = view(w, h);
        for lights in [1, 40] {
            let (scene, surfaces) = grid(4, lights, 40.0);
            // Culling on: 40 lights take 16×16 tiles; culling off: every light, in strips.
            let options = |culling| RenderOptions { culling, ..Default::default() };
            let (diff, stats, truth) = render_pair(
                &ctx,
                &scene,
                &surfaces,
                &view,
                options(Culling::TilePass),
                options(Culling::Off),
                "partial workgroups",
            );
            println!("{w}×{h}, {lights} lights: culled vs brute max {diff:.2e}; vs truth max {:.2e}, within 2/255 {:.3} %, {} of {} pixels with geometry", stats.max, 100.0 * stats.within_2_255, truth.pixels.iter().filter(|p| p.is_some()).count(), w * h);
            assert!(diff < 1e-5, "{w}×{h}, {lights} lights: tiles and strips differ by {diff}");
            assert!(truth.pixels.iter().all(|p| p.is_some()), "{w}×{h}: the grid must cover the image");
            assert!(
                stats.max > 0.0 && stats.within_2_255 >= 0.999,
                "{w}×{h}, {lights} lights vs truth: {:.3} % within 2/255",
                100.0 * stats.within_2_255
            );
        }
    }
}

#[test]
fn the_unrolled_loop_without_culling_gives_the_loops_image() {
    // Without culling, up to UNROLLED_MAX_LIGHTS lights take the unrolled loop (straight-line, every
    // lane computing every light); with culling only up to CULL_MIN_LIGHTS. The loop that is not
    // unrolled runs the same terms in the same order: the images agree within 1e-6.
    let kinds = |n: u32| [2, n - 2, 0, 0];
    assert_eq!(
        LightLoop::choose(kinds(UNROLLED_MAX_LIGHTS), Culling::Off, true),
        LightLoop::Unrolled(kinds(UNROLLED_MAX_LIGHTS))
    );
    assert_eq!(LightLoop::choose(kinds(UNROLLED_MAX_LIGHTS + 1), Culling::Off, true), LightLoop::All);
    assert_eq!(LightLoop::choose(kinds(CULL_MIN_LIGHTS), Culling::TilePass, true), LightLoop::Unrolled(kinds(CULL_MIN_LIGHTS)));
    assert_eq!(LightLoop::choose(kinds(CULL_MIN_LIGHTS + 1), Culling::TilePass, true), LightLoop::Tiled);
    assert_eq!(LightLoop::choose(kinds(9), Culling::Off, false), LightLoop::All);
    let ctx = common::gpu::real_context();
    // 330 × 250: the strips (64×4, narrow) do not tile it, and the grid leaves background around it.
    let (w, h) = (330, 250);
    let view = view(w, h);
    let looped = Specialization { unrolled_lights: false, ..Specialization::ALL };
    for lights in [9, 40, UNROLLED_MAX_LIGHTS as usize] {
        let (mut scene, surfaces) = grid(4, lights, 4.0);
        // Every kind: two directional lights, then point lights and spot lights of both falloffs
        // (the host orders them by kind), half of the local lights without a range.
        for (i, light) in scene.lights.iter_mut().enumerate() {
            light.direction = DVec3::new(0.1 * (i % 5) as f64 - 0.2, 0.1, -1.0).normalize();
            light.kind = match i % 4 {
                _ if i < 2 => LightKind::Directional,
                0 => LightKind::Spot { inner_cone: 0.2, outer_cone: 0.8, falloff: SpotFalloff::Exponent(6.0) },
                2 => LightKind::Spot { inner_cone: 0.3, outer_cone: 0.7, falloff: SpotFalloff::Smooth },
                _ => LightKind::Point,
            };
            if i % 2 == 1 {
                light.attenuation = Attenuation::Khr { range: None };
            }
        }
        let options = |specialization| RenderOptions { specialization, culling: Culling::Off, ..Default::default() };
        let what = format!("{lights} lights, culling off");
        let (diff, stats, _) = render_pair(&ctx, &scene, &surfaces, &view, options(Specialization::ALL), options(looped), &what);
        println!("{what}: unrolled vs loop max {diff:.2e}; vs truth max {:.2e}", stats.max);
        assert!(diff < 1e-6, "{what}: the unrolled loop differs from the loop by {diff}");
        assert!(
            stats.max > 0.0 && stats.within_2_255 >= 0.999,
            "{what} vs truth: {:.3} % within 2/255",
            100.0 * stats.within_2_255
        );
    }
    // The benchmark's scene (`illume bench perf`), as its brute-force rows render it.
    for lights in [16, 64] {
        let built = Builtin::LightField { lights, spheres_per_side: 4, segments: 16 }.build().unwrap();
        let view = View::new(&built.camera, 320, 180);
        let options = |specialization| RenderOptions { specialization, culling: Culling::Off, ..Default::default() };
        let what = format!("light field, {lights} lights, culling off");
        let (diff, _, _) =
            render_pair(&ctx, &built.scene, &built.surfaces, &view, options(Specialization::ALL), options(looped), &what);
        println!("{what}: unrolled vs loop max {diff:.2e}");
        assert!(diff < 1e-6, "{what}: the unrolled loop differs from the loop by {diff}");
    }
}
