//! `--shading auto` on the built-in auto scene: each mesh gets the method its content needs, and the
//! image stays within the tolerance of the f64 truth (where per-pixel Phong does).

mod common;

use illume::compare::compare;
use illume::options::{Shading, ShadingMethod};
use illume::reference::render_truth;
use illume::scene::builtin::Builtin;
use illume::{GpuScene, RenderOptions, SpecularModel};

#[test]
fn auto_picks_cheap_methods_where_they_suffice_and_stays_within_tolerance() {
    let ctx = common::gpu::context();
    let built = Builtin::Auto { segments: 128 }.build().unwrap();
    let (view, scene, surfaces) = (built.view(480, 320), built.scene, built.surfaces);
    let gpu = GpuScene::new(&ctx, &scene).unwrap();
    let options = RenderOptions { shading: Shading::Auto { tolerance: 2.0 }, ..Default::default() };
    let choices = illume::auto::choose(&scene, &gpu.meshes, &view, options.specular, 2.0);
    for c in &choices {
        println!("{:24} {:?}: {}", c.mesh, c.method, c.reason);
    }
    let methods: Vec<ShadingMethod> = choices.iter().map(|c| c.method).collect();
    assert_eq!(methods[2], ShadingMethod::Phong, "the glossy sphere needs Phong");
    assert!(methods[..2].iter().all(|&m| m != ShadingMethod::Phong), "matte meshes should not need Phong: {methods:?}");

    let truth = render_truth(&scene, &surfaces, &view, SpecularModel::BlinnPhong);
    let auto = ctx.render(&scene, &gpu, &view, &options).unwrap();
    let phong = ctx
        .render(&scene, &gpu, &view, &RenderOptions { shading: Shading::All(ShadingMethod::Phong), ..options.clone() })
        .unwrap();
    common::gpu::assert_clean(&ctx, "auto shading");
    let (a, p) = (compare(&auto.pixels, &truth, scene.background), compare(&phong.pixels, &truth, scene.background));
    println!("auto: p99 {:.2}/255, max {:.2}/255, within 2/255 {:.3} %", a.p99 * 255.0, a.max * 255.0, 100.0 * a.within_2_255);
    println!("phong: p99 {:.2}/255, max {:.2}/255, within 2/255 {:.3} %", p.p99 * 255.0, p.max * 255.0, 100.0 * p.within_2_255);
    // Silhouette pixels (mesh edge vs true sphere) are outside any method's control: judge the 99th
    // percentile, and require auto to lose at most 0.1 % of pixels to the tolerance compared with Phong.
    assert!(a.p99 * 255.0 <= 2.0, "auto p99 error {:.2}/255 exceeds the tolerance", a.p99 * 255.0);
    assert!(a.within_2_255 >= p.within_2_255 - 0.001, "auto {:.4} vs phong {:.4} within 2/255", a.within_2_255, p.within_2_255);
}
