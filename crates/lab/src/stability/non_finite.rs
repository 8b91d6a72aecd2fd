//! Case 11: NaN and ±Inf in material and light parameters that got past loading (scenes built in
//! code and changed after validation). The f64 reference follows the same rules as the GPU, so the
//! per-pixel methods are measured against it; every method must produce finite pixels.

use super::common::*;
use super::CaseReport;
use glam::DVec3;
use illume::camera::look_at;
use illume::options::SpecularModel;
use illume::reference::{render_truth, Surface};
use illume::renderer::Context;
use illume::scene::builtin::grid_quad;
use illume::scene::{Attenuation, LightKind, Scene, SceneBuilder, SpotFalloff};
use illume::GpuScene;
use illume::Result;

pub const NAME: &str = "NaN/Inf in material and light parameters past loading";

type Break = fn(&mut Scene);

/// (what is broken, how). Light 0 is a point light, light 1 a directional light.
const BREAKS: [(&str, Break); 17] = [
    ("kd.r = NaN", |s| s.materials[0].kd.x = f64::NAN),
    ("ks = +Inf", |s| s.materials[0].ks = DVec3::INFINITY),
    ("ka = NaN", |s| s.materials[0].ka = DVec3::NAN),
    ("shininess = NaN", |s| s.materials[0].shininess = f64::NAN),
    ("shininess = +Inf", |s| s.materials[0].shininess = f64::INFINITY),
    ("point intensity = NaN", |s| s.lights[0].intensity = DVec3::NAN),
    ("point intensity = +Inf", |s| s.lights[0].intensity = DVec3::INFINITY),
    ("point position = NaN", |s| s.lights[0].position = DVec3::NAN),
    ("point position = +Inf", |s| s.lights[0].position = DVec3::INFINITY),
    ("directional direction = NaN", |s| s.lights[1].direction = DVec3::NAN),
    ("attenuation kc = kl = kq = 0", |s| s.lights[0].attenuation = Attenuation::Polynomial { kc: 0.0, kl: 0.0, kq: 0.0 }),
    ("attenuation kc = NaN", |s| s.lights[0].attenuation = Attenuation::Polynomial { kc: f64::NAN, kl: 0.0, kq: 0.0 }),
    ("KHR range = NaN", |s| s.lights[0].attenuation = Attenuation::Khr { range: Some(f64::NAN) }),
    ("spot outer cone = NaN (smooth)", |s| {
        s.lights[0].kind = LightKind::Spot { inner_cone: 0.0, outer_cone: f64::NAN, falloff: SpotFalloff::Smooth };
        s.lights[0].direction = DVec3::NEG_Z;
    }),
    ("spot outer cone = NaN (exponent)", |s| {
        s.lights[0].kind = LightKind::Spot { inner_cone: 0.0, outer_cone: f64::NAN, falloff: SpotFalloff::Exponent(4.0) };
        s.lights[0].direction = DVec3::NEG_Z;
    }),
    ("ambient = +Inf", |s| s.ambient = DVec3::INFINITY),
    ("vertex normal = NaN (one vertex)", |s| s.vertices[12].normal = [f32::NAN; 3]),
];

/// A 4 × 4 plane of 4 × 4 cells (vertex 12 is the centre) under a point and a directional light.
fn base() -> Result<(Scene, Surface)> {
    let mut b = SceneBuilder::new().ambient(DVec3::splat(0.1)).background(DVec3::new(0.0, 0.0, 1.0));
    let m = b.material(material(1.0, DVec3::new(0.6, 0.5, 0.4), 0.4, 20.0));
    let s = grid_quad(&mut b, DVec3::new(-2.0, -2.0, 0.0), DVec3::new(4.0, 0.0, 0.0), DVec3::new(0.0, 4.0, 0.0), 4, m);
    b.light(point_light(DVec3::new(0.3, 0.5, 1.5), 0.8, NO_FALLOFF));
    b.light(directional_light(DVec3::new(-0.3, 0.2, -1.0), 0.4));
    Ok((b.build()?, s))
}

pub fn non_finite_parameters(ctx: &Context) -> Result<CaseReport> {
    let mut run = Run::new(ctx, 11, NAME);
    let view = view(&look_at(DVec3::new(0.0, -1.0, 3.0), DVec3::ZERO, DVec3::Z, 1.0, 0.1), 64);
    for (what, break_it) in BREAKS {
        let (mut scene, surface) = base()?;
        break_it(&mut scene);
        let rejected = illume::scene::validate::validate(&scene).is_err();
        run.at_least("reference", format!("validation rejects it (1 = yes), {what}"), rejected as u8 as f64, 1.0);
        let gpu = GpuScene::new(ctx, &scene)?;
        // Broken normals need the mesh's own interpolation; everything else is the analytic plane.
        let truth = if what.starts_with("vertex normal") {
            mesh_truth(&scene, &view, SpecularModel::BlinnPhong, true)
        } else {
            render_truth(&scene, &[surface], &view, SpecularModel::BlinnPhong)
        };
        for method in METHODS {
            let out = run.render(&scene, &gpu, &view, method, &options())?;
            let rel = max_relative_error(&out.pixels, &truth);
            let quantity = format!("max relative error vs reference, {what}");
            run.at_most_if(is_per_pixel(method), &name(method), quantity, rel, 2.0 * STEP);
        }
    }
    run.note("Rules (glsl/lighting.glsl, mirrored in src/reference/lighting.rs): a light whose contribution at a point is NaN in any channel contributes nothing there; an ambient term that is NaN is 0; the pixel's sum is clamped to [0, 3.4028235e38], so +Inf (an infinite intensity, ks or ambient, or 1/0 attenuation) saturates at the largest f32. The base of every pow is clamped to <= 1 and a base of 1 gives 1 for any exponent. Validation rejects every one of these scenes; these rules only keep a scene that skipped validation from writing NaN or Inf.");
    run.note("Plane 4 x 4 at z = 0, 4 x 4 cells; point light (0.3, 0.5, 1.5), intensity 0.8, no falloff; directional light 0.4; kd (0.6, 0.5, 0.4), ks 0.4, shininess 20, ambient 0.1. Errors are |GPU - reference| / max(1, |reference|).");
    Ok(run.finish())
}
