//! Case 13: geometry and near planes at the edge of f32's range. A quad of ±1e8 extent seen from 2
//! units projects its vertices ~1e8 image half-widths beside the view, where lavapipe's rasteriser
//! loses triangles (half the image); a znear of 1e-38 is not a normal f32 and GPUs flush it (and
//! every reversed-Z depth znear / distance) to 0, the far plane. illume refuses both with an error
//! naming the value (`View::check_range`, scene validation) and renders the nearby cases that f32
//! still represents exactly as the truth says.

use super::common::*;
use super::CaseReport;
use glam::DVec3;
use illume::camera::{look_at, View};
use illume::options::SpecularModel;
use illume::reference::{render_truth, Surface};
use illume::renderer::Context;
use illume::scene::builtin::grid_quad;
use illume::scene::{Camera, Scene, SceneBuilder};
use illume::GpuScene;
use illume::Result;

pub const NAME: &str = "f32 range: ±1e8 extents, znear 1e-38";

/// A square of half-extent `half` in the plane z = 0 (two triangles) under a directional light, and
/// its surface.
fn square(half: f64) -> Result<(Scene, Surface)> {
    let mut b = SceneBuilder::new().ambient(DVec3::splat(0.1)).background(DVec3::new(0.0, 0.0, 1.0));
    let m = b.material(material(1.0, DVec3::new(0.6, 0.5, 0.4), 0.3, 20.0));
    let s = grid_quad(
        &mut b,
        DVec3::new(-half, -half, 0.0),
        DVec3::new(2.0 * half, 0.0, 0.0),
        DVec3::new(0.0, 2.0 * half, 0.0),
        1,
        m,
    );
    b.light(directional_light(DVec3::new(-0.3, 0.2, -1.0), 0.8));
    Ok((b.build()?, s))
}

/// A camera on the +Z axis at `height`, looking at the origin, with near plane `znear`.
fn above(height: f64, znear: f64) -> Camera {
    look_at(DVec3::new(0.0, 0.0, height), DVec3::ZERO, DVec3::Y, 0.9, znear)
}

/// Renders every method and measures against the truth: the largest colour error where both show
/// the square, and the pixels the truth covers that the GPU left as background (the lost half).
fn measure(run: &mut Run<'_>, scene: &Scene, surface: Surface, view: &View, what: &str) -> Result<()> {
    let gpu = GpuScene::new(run.ctx, scene)?;
    let truth = render_truth(scene, &[surface], view, SpecularModel::BlinnPhong);
    for method in METHODS {
        let out = run.render(scene, &gpu, view, method, &options())?;
        let shown = covered(&out.pixels, scene.background);
        let lost = truth.pixels.iter().zip(&shown).filter(|(t, s)| t.is_some() && !**s).count();
        let (colour, _) = max_error_where(&out.pixels, &truth, |i| shown[i]);
        run.at_most(&name(method), format!("pixels of the square lost, {what}"), lost as f64, 0.0);
        run.at_most_if(is_per_pixel(method), &name(method), format!("max colour error, {what}"), colour, 2.0 * STEP);
    }
    Ok(())
}

/// Whether every method's render of `view` is refused with an error naming the value (the render
/// runs `View::check_range` itself, so a caller cannot skip it).
fn render_refused(run: &mut Run<'_>, scene: &Scene, view: &View) -> Result<bool> {
    let gpu = GpuScene::new(run.ctx, scene)?;
    let mut refused = true;
    for method in METHODS {
        refused &= matches!(run.render(scene, &gpu, view, method, &options()), Err(illume::Error::Options(_)));
    }
    Ok(refused)
}

pub fn numeric_range(ctx: &Context) -> Result<CaseReport> {
    let mut run = Run::new(ctx, 13, NAME);
    let side = 64;

    // (a) ±1e8 from 2 units: refused by the check and by the render (on lavapipe it would lose half the image).
    let (scene, surface) = square(1e8)?;
    let close = view(&above(2.0, 0.1), side);
    let refused = close.check_range(&scene).is_err();
    run.at_least("reference", "View::check_range refuses ±1e8 seen from 2 (1 = yes)", refused as u8 as f64, 1.0);
    let refused = render_refused(&mut run, &scene, &close)?;
    run.at_least("reference", "Context::render refuses ±1e8 seen from 2, every method (1 = yes)", refused as u8 as f64, 1.0);
    // (b) The same square framed whole (from 2.4e8): accepted, and exact.
    let far = view(&above(2.4e8, 1e6), side);
    run.at_least(
        "reference",
        "View::check_range accepts ±1e8 seen from 2.4e8 (1 = yes)",
        far.check_range(&scene).is_ok() as u8 as f64,
        1.0,
    );
    measure(&mut run, &scene, surface, &far, "±1e8 seen from 2.4e8")?;
    // (c) ±1e6 from 2 units: within range (the image is inside the square): accepted, exact.
    let (scene, surface) = square(1e6)?;
    run.at_least(
        "reference",
        "View::check_range accepts ±1e6 seen from 2 (1 = yes)",
        close.check_range(&scene).is_ok() as u8 as f64,
        1.0,
    );
    measure(&mut run, &scene, surface, &close, "±1e6 seen from 2")?;

    // (d) znear 1e-38 (below the smallest normal f32, 1.18e-38): refused by validation.
    let (mut scene, surface) = square(1.0)?;
    scene.cameras.push(above(2.0, 1e-38));
    let refused = illume::scene::validate::validate(&scene).is_err();
    run.at_least("reference", "validation refuses znear 1e-38 (1 = yes)", refused as u8 as f64, 1.0);
    // A scene changed after validation: the render itself refuses the view.
    let tiny = view(&scene.cameras[0], side);
    let refused = render_refused(&mut run, &scene, &tiny)?;
    run.at_least("reference", "Context::render refuses znear 1e-38, every method (1 = yes)", refused as u8 as f64, 1.0);
    // (e) znear 1e-30, the square 2 away: depth 5e-31 is a normal f32: accepted, exact.
    scene.cameras[0] = above(2.0, 1e-30);
    let small = view(&scene.cameras[0], side);
    let accepted = illume::scene::validate::validate(&scene).is_ok() && small.check_range(&scene).is_ok();
    run.at_least("reference", "znear 1e-30 with the square 2 away is accepted (1 = yes)", accepted as u8 as f64, 1.0);
    measure(&mut run, &scene, surface, &small, "znear 1e-30, 2 away")?;
    // (f) znear 1e-30 with the square 1e9 away: depth 1e-39 would be flushed: refused by the view check.
    let (scene, _) = square(1e9)?;
    let distant = view(&above(1e9, 1e-30), side);
    let refused = distant.check_range(&scene).is_err();
    run.at_least("reference", "View::check_range refuses znear 1e-30 for a square 1e9 away (1 = yes)", refused as u8 as f64, 1.0);

    run.note("Rule: a vertex in front of the camera may project at most 2^22 (4.2e6) image half-widths from the view's centre (illume::camera::MAX_NDC); lavapipe's rasteriser loses triangles from about 1.3e7 on, although the Vulkan spec requires clipping. Vertices behind the near plane do not count: near-plane clipping is exact. Beyond the limit the command line refuses the view with an error naming the value ('move the camera back or split the mesh').");
    run.note("Rule: znear must be a normal f32 (>= 1.18e-38; validation) and the reversed-Z depth znear / distance of every vertex must be too (View::check_range): GPUs flush denormals to 0, which is the far plane, and the surface disappears. Position coordinates beyond ±2^62 are refused by validation: the shaders' f32 squared distances would overflow.");
    Ok(run.finish())
}
