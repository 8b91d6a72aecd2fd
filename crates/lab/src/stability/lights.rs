//! Cases 8 and 10: spotlights at the edges of their parameter ranges, and very many or very bright
//! lights (accumulation overflow).

use super::common::*;
use super::CaseReport;
use glam::DVec3;
use illume::camera::look_at;
use illume::options::{Culling, RenderOptions, ShadingMethod, SpecularModel};
use illume::reference::lighting::spot_attenuation;
use illume::reference::{render_truth, Surface, TruthImage};
use illume::renderer::Context;
use illume::scene::builtin::grid_quad;
use illume::scene::{Attenuation, Light, LightKind, Scene, SceneBuilder, SpotFalloff};
use illume::GpuScene;
use illume::Result;
use std::f64::consts::FRAC_PI_2;

pub const SPOT: &str = "Spotlights: cutoff, cones 0 and pi/2, exponents 0 and huge, zero direction";
pub const MANY: &str = "Very many (4225) and very bright lights: accumulation overflow";

fn spot(position: DVec3, direction: DVec3, inner: f64, outer: f64, falloff: SpotFalloff) -> Light {
    Light {
        name: None,
        kind: LightKind::Spot { inner_cone: inner, outer_cone: outer, falloff },
        position,
        direction,
        intensity: DVec3::splat(2.0),
        attenuation: Attenuation::Polynomial { kc: 1.0, kl: 0.0, kq: 0.0 },
    }
}

/// A 4 × 4 plane of 16 × 16 cells lit by `light`; built unvalidated when `validated` is false.
fn spot_plane(light: Light, validated: bool) -> Result<(Scene, Surface)> {
    let mut b = SceneBuilder::new().ambient(DVec3::splat(0.05)).background(DVec3::new(0.0, 0.0, 1.0));
    let m = b.material(material(1.0, DVec3::new(0.6, 0.5, 0.4), 0.3, 20.0));
    let s = grid_quad(&mut b, DVec3::new(-2.0, -2.0, 0.0), DVec3::new(4.0, 0.0, 0.0), DVec3::new(0.0, 4.0, 0.0), 16, m);
    if validated {
        b.light(light);
        Ok((b.build()?, s))
    } else {
        let mut scene = b.build()?;
        scene.lights.push(light);
        Ok((scene, s))
    }
}

/// Case 8. A spotlight 2 above a plane (or 0.5 above it, pointing sideways, for the π/2 cone).
/// Pixels whose f64 cos θ lies within 1e-5 of the cutoff are left out where the falloff has a step
/// there (the f32 and f64 sides of a step may differ); their number is reported.
pub fn spotlights(ctx: &Context) -> Result<CaseReport> {
    let mut run = Run::new(ctx, 8, SPOT);
    let view = view(&look_at(DVec3::new(0.0, -1.0, 3.0), DVec3::ZERO, DVec3::Z, 1.0, 0.1), 96);
    // The axis through a pixel centre's point, so that a beam narrower than a pixel (exponent 1e6)
    // is sampled on its axis.
    let top = DVec3::new(0.0, 0.0, 2.0);
    let down = (plane_hit(&view, 52, 45) - top).normalize();
    let (side, sideways) = (DVec3::new(0.0, 0.0, 0.5), DVec3::X);
    let ex = SpotFalloff::Exponent;
    let cases: Vec<(&str, Light, bool, bool)> = vec![
        // (what, light, valid scene, step at the cutoff)
        ("exponent 2, outer 0.5 (cutoff)", spot(top, down, 0.0, 0.5, ex(2.0)), true, true),
        ("smooth, inner 0.3, outer 0.5", spot(top, down, 0.3, 0.5, SpotFalloff::Smooth), true, false),
        ("exponent 2, outer cone 0", spot(top, down, 0.0, 0.0, ex(2.0)), true, true),
        ("smooth, outer cone 0", spot(top, down, 0.0, 0.0, SpotFalloff::Smooth), true, false),
        ("exponent 0, outer pi/2, sideways", spot(side, sideways, 0.0, FRAC_PI_2, ex(0.0)), true, true),
        ("exponent 2, outer pi/2, sideways", spot(side, sideways, 0.0, FRAC_PI_2, ex(2.0)), true, false),
        ("smooth, inner = outer = pi/2, sideways", spot(side, sideways, FRAC_PI_2, FRAC_PI_2, SpotFalloff::Smooth), true, false),
        ("exponent 1e4, outer 0.5", spot(top, down, 0.0, 0.5, ex(1e4)), true, false),
        ("exponent 1e6, outer 0.5", spot(top, down, 0.0, 0.5, ex(1e6)), true, false),
        ("exponent 1e39 (inf in f32), outer 0.5", spot(top, down, 0.0, 0.5, ex(1e39)), false, false),
        ("zero direction, exponent 0, outer pi/2", spot(top, DVec3::ZERO, 0.0, FRAC_PI_2, ex(0.0)), false, false),
        ("zero direction, smooth, outer pi/2", spot(top, DVec3::ZERO, 0.0, FRAC_PI_2, SpotFalloff::Smooth), false, false),
    ];
    for (what, light, valid, step) in cases {
        let (scene, surface) = spot_plane(light.clone(), valid)?;
        if !valid {
            let rejected = illume::scene::validate::validate(&scene).is_err();
            run.at_least("reference", format!("validation rejects it (1 = yes), {what}"), rejected as u8 as f64, 1.0);
        }
        let LightKind::Spot { outer_cone, falloff, .. } = light.kind else { unreachable!() };
        let gpu = GpuScene::new(ctx, &scene)?;
        let truth = render_truth(&scene, &[surface], &view, SpecularModel::BlinnPhong);
        let cos_outer = outer_cone.cos();
        let on_step: Vec<bool> = (0..truth.pixels.len())
            .map(|i| {
                step && mesh_hit(&scene, &view, i)
                    .is_some_and(|h| (light.direction.dot((h.point - light.position).normalize()) - cos_outer).abs() < 1e-5)
            })
            .collect();
        if step {
            run.report(
                "reference",
                format!("pixels within 1e-5 of the cutoff, {what}"),
                on_step.iter().filter(|&&s| s).count() as f64,
            );
        }
        let exponent = if let SpotFalloff::Exponent(e) = falloff { e } else { 0.0 };
        for method in METHODS {
            let out = run.render(&scene, &gpu, &view, method, &options())?;
            let (max, _) = max_error_where(&out.pixels, &truth, |i| !on_step[i]);
            let quantity = format!("max error, {what}");
            // f32 cos θ near 1 is good to a few ulps: relative error of cos^e is e·δ (as in the shininess case).
            // An exponent beyond f32 (1e39) is +Inf on the GPU: cos^∞ = 0 for cos < 1 on both sides.
            let sensitivity = if exponent > f32::MAX as f64 { 0.0 } else { (exponent * 2.0 * f64::from(f32::EPSILON)).min(1.0) };
            run.at_most_if(is_per_pixel(method), &name(method), quantity, max, 2.0 * STEP + 2.0 * 0.9 * sensitivity);
        }
    }
    // Exactly at the cutoff, in f64: cos θ = cos(outer) counts as inside (the test is cos θ < cos outer).
    let (outer, e) = (0.5f64, 2.0);
    let c = outer.cos();
    let l = DVec3::new((1.0 - c * c).sqrt(), 0.0, c);
    run.at_least(
        "reference",
        "exponent falloff at cos theta = cos outer exactly (= cos^e)",
        spot_attenuation(DVec3::NEG_Z, 0.0, outer, ex(e), l),
        c.powf(e),
    );
    run.at_most(
        "reference",
        "smooth falloff at cos theta = cos outer exactly",
        spot_attenuation(DVec3::NEG_Z, 0.3, outer, SpotFalloff::Smooth, l),
        0.0,
    );
    run.note("Rules: exponent falloff is 0 where cos theta < cos(outer) and cos theta^e inside (the rim itself is inside; e = 0 means no falloff inside, so pow(0, 0) never happens); smooth falloff is a^2 with a = clamp((cos theta - cos outer) / max(1e-3, cos inner - cos outer), 0, 1), 0 at the rim. Outer cone 0: the cone is the axis alone. A zero spot direction is rejected by validation; one that reaches the renderer makes the spot contribute nothing.");
    run.note("Plane 4 x 4 of 16 x 16 cells, eye (0, -1, 3); spot at (0, 0, 2) pointing down at the point seen at the centre of pixel (52, 45), or at (0, 0, 0.5) pointing along +x for the pi/2 cones; intensity 2, no distance falloff. Gouraud and flat sample the cone at vertices/centroids: a narrow cone is lost or smeared (reported).");
    Ok(run.finish())
}

/// 65 × 65 point lights 1 above the plane, spaced 0.125 (4225 lights), each of `intensity`.
fn light_grid(intensity: f64) -> Vec<Light> {
    let mut lights = Vec::new();
    for j in 0..65 {
        for i in 0..65 {
            let p = DVec3::new(-4.0 + 0.125 * i as f64, -4.0 + 0.125 * j as f64, 1.0);
            lights.push(point_light(p, intensity, Attenuation::Khr { range: None }));
        }
    }
    lights
}

/// Case 10. A plane under 4225 point lights (1/d²): (a) dim ones, each adding ≤ 0.002 but together
/// ~0.8; (b) each 1e30, sum ~2e32, finite; (c) each 1e37, whose sum (~2e39) overflows f32.
/// The f64 truth of (b) and (c) is (a)'s scaled (the scene has no ambient, so the image is linear
/// in the intensities), clamped to the largest f32 as illume's rule says.
pub fn many_and_bright(ctx: &Context) -> Result<CaseReport> {
    let mut run = Run::new(ctx, 10, MANY);
    let view = view(&look_at(DVec3::new(0.0, -1.0, 3.0), DVec3::ZERO, DVec3::Z, 1.0, 0.1), 80);
    let dim = 0.004;
    let mut b = SceneBuilder::new().background(DVec3::new(0.0, 0.0, 1.0));
    let m = b.material(material(0.0, DVec3::new(0.5, 0.45, 0.4), 0.1, 10.0));
    let surface = grid_quad(&mut b, DVec3::new(-2.0, -2.0, 0.0), DVec3::new(4.0, 0.0, 0.0), DVec3::new(0.0, 4.0, 0.0), 8, m);
    let mut scene = b.build()?;
    let gpu = GpuScene::new(ctx, &scene)?;
    scene.lights = light_grid(dim);
    let truth = render_truth(&scene, &[surface], &view, SpecularModel::BlinnPhong);
    let scaled = |k: f64| TruthImage {
        width: truth.width,
        height: truth.height,
        pixels: truth.pixels.iter().map(|p| p.map(|c| (c * k).min(DVec3::splat(f32::MAX as f64)))).collect(),
    };
    for (what, intensity) in [("dim, sum ~0.8", dim), ("1e30 each, sum ~2e32", 1e30), ("1e37 each, sum overflows f32", 1e37)] {
        scene.lights = light_grid(intensity);
        illume::scene::validate::validate(&scene).map_err(illume::Error::InvalidScene)?;
        let truth = scaled(intensity / dim);
        let mut variants: Vec<(ShadingMethod, Culling)> = METHODS.iter().map(|&m| (m, Culling::default())).collect();
        variants.insert(3, (ShadingMethod::Phong, Culling::Off));
        for (method, culling) in variants {
            let out = run.render(&scene, &gpu, &view, method, &RenderOptions { culling, ..options() })?;
            let label = if culling != Culling::Off || method != ShadingMethod::Phong {
                name(method)
            } else {
                "Phong (no culling)".to_string()
            };
            let rel = max_relative_error(&out.pixels, &truth);
            let quantity = format!("max relative error, {what}");
            // 4225 f32 additions: relative error ≤ 4225·2^-24 ≈ 2.5e-4, well inside 2/255.
            run.at_most_if(is_per_pixel(method), &label, quantity, rel, 2.0 * STEP);
            if intensity == 1e37 {
                let saturated = out.pixels.iter().filter(|p| p[..3].contains(&f32::MAX)).count();
                run.report(&label, format!("pixels saturated at f32::MAX, {what}"), saturated as f64);
            }
        }
    }
    run.note("Rule: the accumulated colour is clamped to the largest finite f32 (3.4028235e38) before it is written, so a sum that overflows saturates instead of becoming +Inf; the f64 reference clamps the same way. Lights are a storage buffer and the light count a push constant, so there is no fixed light limit.");
    run.note("Plane 4 x 4 at z = 0, 8 x 8 cells; 65 x 65 lights at height 1 over [-4, 4]^2; kd (0.5, 0.45, 0.4), ks 0.1, shininess 10, no ambient; 80 x 80 pixels. 'Phong (no culling)' is the lighting pass with tiled light culling off.");
    Ok(run.finish())
}
