//! The lighting pass runs only over the pixel rectangle the Phong meshes' bounding boxes can cover
//! (src/renderer/screen_rect.rs); the rest of the image is cleared to the background. The image must
//! not change: checked against `--no-specialize`, which lights the whole image.

mod common;

use illume::options::ShadingMethod;
use illume::{GpuScene, RenderOptions};

#[test]
fn lighting_only_the_phong_meshes_rectangle_leaves_the_image_unchanged() {
    let ctx = common::gpu::context();
    let (scene, _, view) = illume::bench::scenes::auto_scene(32).unwrap();
    let gpu = GpuScene::new(&ctx, &scene).unwrap();
    let base = RenderOptions { width: view.width, height: view.height, ..Default::default() };
    // Ground and matte sphere rasterised (Gouraud), only the glossy sphere deferred; then all Phong.
    for plan in [vec![ShadingMethod::Gouraud, ShadingMethod::Gouraud, ShadingMethod::Phong], vec![ShadingMethod::Phong; 3]] {
        let render = |specialize| ctx.render(&scene, &gpu, &view, &RenderOptions { plan: Some(plan.clone()), specialize, ..base.clone() }).unwrap();
        let (rect, full) = (render(true), render(false));
        common::gpu::assert_clean(&ctx, "lit rectangle");
        let max_diff = rect.pixels.iter().zip(&full.pixels).map(|(a, b)| (0..4).map(|c| (a[c] - b[c]).abs()).fold(0.0f32, f32::max)).fold(0.0, f32::max);
        let invocations = |out: &illume::RenderOutput| out.passes.iter().find(|p| p.name == "lighting").map(|p| p.compute_invocations);
        println!("{plan:?}: max difference {max_diff:.2e}; lighting invocations {:?} vs {:?}", invocations(&rect), invocations(&full));
        assert!(max_diff < 1e-5, "{plan:?}: lighting a rectangle changed the image by {max_diff}");
        if plan[0] == ShadingMethod::Gouraud {
            // The glossy sphere covers a fraction of the image: the pass must have run over fewer pixels.
            let count = |out| invocations(out).flatten().expect("a lighting pass with pipeline statistics (lavapipe has them)");
            let (r, f) = (count(&rect), count(&full));
            assert!(r * 2 < f, "the lighting pass ran {r} invocations for one sphere, {f} for the whole image");
        }
    }
}
