//! Case 12: the method × tessellation matrix — one smooth surface (a sphere with a highlight) meshed
//! from very coarse to fine, every method measured against the analytic sphere.

use super::common::*;
use super::CaseReport;
use glam::DVec3;
use illume::camera::look_at;
use illume::options::{ShadingMethod, SpecularModel};
use illume::reference::{render_truth, TruthImage};
use illume::renderer::Context;
use illume::scene::builtin::uv_sphere;
use illume::scene::{Attenuation, SceneBuilder};
use illume::GpuScene;
use illume::Result;

pub const NAME: &str = "Coarse vs fine tessellation of one smooth surface";

/// Segments around the equator (rings = segments / 2).
const SEGMENTS: [u32; 8] = [6, 8, 12, 16, 24, 32, 64, 128];

/// Per (method, segments): RMSE, p99 error and the highlight's lost fraction against the truth, over
/// the pixels both cover.
pub fn tessellation_matrix(ctx: &Context) -> Result<CaseReport> {
    let mut run = Run::new(ctx, 12, NAME);
    let camera = look_at(DVec3::new(0.0, 0.0, 4.0), DVec3::ZERO, DVec3::Y, 0.7, 0.1);
    let view = view(&camera, 128);
    let mut rmse: Vec<(ShadingMethod, u32, f64)> = Vec::new();
    for segments in SEGMENTS {
        let mut b = SceneBuilder::new().ambient(DVec3::splat(0.05)).background(DVec3::new(0.0, 0.0, 1.0));
        let m = b.material(material(1.0, DVec3::new(0.6, 0.4, 0.3), 0.5, 60.0));
        let surface = uv_sphere(&mut b, DVec3::ZERO, 1.0, segments, m);
        b.light(point_light(DVec3::new(2.0, 2.0, 3.0), 12.0, Attenuation::Khr { range: None }));
        let scene = b.build()?;
        let gpu = GpuScene::new(ctx, &scene)?;
        let truth = render_truth(&scene, &[surface], &view, SpecularModel::BlinnPhong);
        for method in METHODS {
            let out = run.render(&scene, &gpu, &view, method, &options())?;
            // Shading error only: pixels the polygonal silhouette leaves uncovered (or covers beyond
            // the sphere) are counted, not compared.
            let shown = covered(&out.pixels, scene.background);
            if method == ShadingMethod::Phong {
                let missed = truth.pixels.iter().zip(&shown).filter(|(t, c)| t.is_some() && !**c).count();
                run.report("reference", format!("sphere pixels outside the mesh silhouette, {segments} segments"), missed as f64);
            }
            let inside = TruthImage {
                width: truth.width,
                height: truth.height,
                pixels: truth.pixels.iter().zip(&shown).map(|(t, c)| t.filter(|_| *c)).collect(),
            };
            let s = stats(&out, &inside, scene.background);
            run.report(&name(method), format!("RMSE, {segments} segments"), s.rmse);
            run.report(&name(method), format!("p99 error, {segments} segments"), s.p99);
            run.report(&name(method), format!("peak lost, {segments} segments"), s.highlight_loss());
            if segments == SEGMENTS[SEGMENTS.len() - 1] && is_per_pixel(method) {
                run.at_least(&name(method), format!("fraction within 2/255, {segments} segments"), s.within_2_255, 0.99);
            }
            rmse.push((method, segments, s.rmse));
        }
    }
    let at = |m: ShadingMethod, n: u32| rmse.iter().find(|r| r.0 == m && r.1 == n).map_or(f64::NAN, |r| r.2);
    let (coarse, fine) = (SEGMENTS[0], SEGMENTS[SEGMENTS.len() - 1]);
    for method in METHODS {
        // Every method converges to the smooth surface as the mesh is refined.
        run.at_most(&name(method), format!("RMSE {fine} / RMSE {coarse} segments"), at(method, fine) / at(method, coarse), 0.25);
    }
    for method in METHODS {
        // Largest growth of the RMSE from one level to the next finer one: per-pixel shading converges
        // monotonically; Gouraud and flat need not (their sampling of the highlight shifts with the mesh).
        let growth = SEGMENTS.windows(2).map(|w| at(method, w[1]) / at(method, w[0])).fold(0.0, f64::max);
        let quantity = "largest RMSE(next level) / RMSE(level)";
        run.at_most_if(is_per_pixel(method), &name(method), quantity, growth, 1.05);
    }
    for &n in &SEGMENTS[2..] {
        // From 12 segments on, interpolating normals is never worse than interpolating colours, and
        // interpolating colours never worse than one colour per triangle.
        run.at_most(
            "Phong",
            format!("RMSE / Gouraud's, {n} segments"),
            at(ShadingMethod::Phong, n) / at(ShadingMethod::Gouraud, n),
            1.0,
        );
        run.at_most(
            "Gouraud",
            format!("RMSE / Flat's, {n} segments"),
            at(ShadingMethod::Gouraud, n) / at(ShadingMethod::Flat, n),
            1.0,
        );
    }
    // The wrong ones are measurably wrong at a typical coarse tessellation.
    run.at_least("Flat", "RMSE, 16 segments (must be wrong)", at(ShadingMethod::Flat, 16), 0.02);
    run.note("UV sphere of radius 1 at 6 to 128 segments (rings = segments / 2), eye at (0, 0, 4), 128 x 128; point light (KHR 1/d^2, intensity 12) at (2, 2, 3); kd (0.6, 0.4, 0.3), ks 0.5, shininess 60. Errors over the pixels both the true sphere and the mesh cover (the polygonal silhouette is reported as a pixel count, the same for every method).");
    Ok(run.finish())
}
