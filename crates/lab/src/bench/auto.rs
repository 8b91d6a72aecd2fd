//! `illume bench auto`: `--shading auto` against all-Phong (and all-flat, all-Gouraud) on the built-in
//! auto scene — GPU frame time (median) and error against the f64 truth — to back the claim that auto
//! stays within its tolerance while being no slower than Phong everywhere.

use crate::stats::median;
use illume::compare::compare;
use illume::options::{RenderOptions, Shading, ShadingMethod, SpecularModel};
use illume::reference::render_truth;
use illume::renderer::Context;
use illume::scene::builtin::Builtin;
use illume::Result;
use illume::{FrameTargets, GpuScene};

#[derive(Clone, Debug, serde::Serialize)]
pub struct AutoRow {
    pub method: String,
    pub segments: u32,
    pub width: u32,
    pub height: u32,
    pub frame_ms: f64,
    pub p99_255: f64,
    pub rmse_255: f64,
    pub within_2_255: f64,
    pub plan: String,
}

pub fn run(ctx: &Context, segments: u32, (width, height): (u32, u32), repeats: usize, tolerance: f64) -> Result<Vec<AutoRow>> {
    let built = Builtin::Auto { segments }.build()?;
    let view = built.view(width, height);
    let scene = built.scene;
    let gpu = GpuScene::new(ctx, &scene)?;
    let truth = render_truth(&scene, &built.surfaces, &view, SpecularModel::BlinnPhong);
    let base = RenderOptions::default();
    let targets = FrameTargets::new(ctx, width, height, base.layout)?;
    let mut rows = Vec::new();
    let auto = Shading::Auto { tolerance };
    for shading in
        [Shading::All(ShadingMethod::Phong), auto, Shading::All(ShadingMethod::Gouraud), Shading::All(ShadingMethod::Flat)]
    {
        let (method, mut options) = match shading {
            Shading::All(m) => (format!("{m:?}"), RenderOptions { shading: Shading::All(m), ..base.clone() }),
            _ => ("Auto".to_string(), base.clone()),
        };
        let mut plan = String::new();
        if let Shading::Auto { tolerance } = shading {
            // Decided once, as `illume render` does; the decision's CPU time is not part of the frame.
            let choices = illume::auto::choose(&scene, &gpu.meshes, &view, options.specular, tolerance);
            plan = choices.iter().map(|c| format!("{}: {:?}", c.mesh, c.method)).collect::<Vec<_>>().join("; ");
            options.shading = Shading::Plan(choices.into_iter().map(|c| c.method).collect());
        }
        ctx.render_into(&scene, &gpu, &view, &options, &targets)?; // warm-up: first use compiles shaders
        let mut times = Vec::new();
        let mut last = None;
        for _ in 0..repeats.max(1) {
            let out = ctx.render_into(&scene, &gpu, &view, &options, &targets)?;
            times.push(out.passes.iter().map(|p| p.ms).sum::<f64>());
            last = Some(out);
        }
        let stats = compare(&last.expect("at least one frame").pixels, &truth, scene.background);
        rows.push(AutoRow {
            method,
            segments,
            width,
            height,
            frame_ms: median(times),
            p99_255: stats.p99 * 255.0,
            rmse_255: stats.rmse * 255.0,
            within_2_255: stats.within_2_255,
            plan,
        });
    }
    Ok(rows)
}
