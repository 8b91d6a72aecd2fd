//! The lighting pass runs only over the pixel rectangle the Phong meshes' bounding boxes can cover
//! (src/passes/lit_rect.rs); the rest of the image is cleared to the background. The image must
//! not change: checked against `--no-specialize`, which lights the whole image, with the scene's few
//! lights (unrolled loop) and with enough for tiled culling (tile lists numbered over the rectangle).

mod common;

use glam::DVec3;
use illume::compare::max_abs_diff;
use illume::options::{Shading, ShadingMethod, Specialization};
use illume::scene::builtin::Builtin;
use illume::scene::{Attenuation, Light, LightKind};
use illume::{GpuScene, RenderOptions};

#[test]
fn lighting_only_the_phong_meshes_rectangle_leaves_the_image_unchanged() {
    let ctx = common::gpu::real_context();
    let built = Builtin::Auto { segments: 32 }.build().unwrap();
    let (view, few) = (built.view(480, 320), built.scene);
    // The scene's own few lights take the unrolled pipeline; with 12 more point lights around it
    // the frame takes tiled culling, whose tile lists are numbered over the rectangle.
    let mut many = few.clone();
    let (lo, hi) = many.vertices.iter().fold((DVec3::splat(f64::MAX), DVec3::splat(f64::MIN)), |(lo, hi), v| {
        let p = DVec3::from(v.position.map(f64::from));
        (lo.min(p), hi.max(p))
    });
    let (center, radius) = (0.5 * (lo + hi), 0.5 * (hi - lo).length());
    for i in 0..12 {
        let a = i as f64 * std::f64::consts::TAU / 12.0;
        let position = center + radius * DVec3::new(0.6 * a.cos(), 0.6 * a.sin(), 0.3 + 0.05 * i as f64);
        many.lights.push(Light {
            name: None,
            kind: LightKind::Point,
            position,
            direction: DVec3::NEG_Z,
            intensity: DVec3::splat(0.02 * radius * radius),
            attenuation: Attenuation::Khr { range: Some(0.8 * radius) },
        });
    }
    for scene in [few, many] {
        let gpu = GpuScene::new(&ctx, &scene).unwrap();
        let base = RenderOptions::default();
        // Ground and matte sphere rasterised (Gouraud), only the glossy sphere deferred; then all Phong.
        for plan in [vec![ShadingMethod::Gouraud, ShadingMethod::Gouraud, ShadingMethod::Phong], vec![ShadingMethod::Phong; 3]] {
            let render = |specialization| {
                ctx.render(
                    &scene,
                    &gpu,
                    &view,
                    &RenderOptions { shading: Shading::Plan(plan.clone()), specialization, ..base.clone() },
                )
                .unwrap()
            };
            let (rect, full) = (render(Specialization::ALL), render(Specialization::NONE));
            common::gpu::assert_clean(&ctx, "lit rectangle");
            let max_diff = max_abs_diff(&rect.pixels, &full.pixels, 4);
            let invocations =
                |out: &illume::RenderOutput| out.passes.iter().find(|p| p.name == "lighting").map(|p| p.compute_invocations);
            println!(
                "{} lights, {plan:?}: max difference {max_diff:.2e}; lighting invocations {:?} vs {:?}",
                scene.lights.len(),
                invocations(&rect),
                invocations(&full)
            );
            assert!(max_diff < 1e-5, "{plan:?}: lighting a rectangle changed the image by {max_diff}");
            if plan[0] == ShadingMethod::Gouraud {
                // The glossy sphere covers a fraction of the image: the pass must have run over fewer pixels.
                let count =
                    |out| invocations(out).flatten().expect("a lighting pass with pipeline statistics (lavapipe has them)");
                let (r, f) = (count(&rect), count(&full));
                assert!(r * 2 < f, "the lighting pass ran {r} invocations for one sphere, {f} for the whole image");
            }
        }
    }
}
