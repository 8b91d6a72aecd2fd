//! Cases 4–6: where a term of the equation is undefined or degenerate — pow's edge cases, a light
//! at or in the shaded surface, the half vector of opposite L and V, and which side of a surface is lit.

use super::common::*;
use super::CaseReport;
use glam::DVec3;
use illume::camera::look_at;
use illume::options::{RenderOptions, SpecularModel};
use illume::reference::lighting::light_contribution;
use illume::reference::{render_truth, Surface};
use illume::renderer::Context;
use illume::scene::builtin::grid_quad;
use illume::scene::{Attenuation, Scene, SceneBuilder};
use illume::GpuScene;
use illume::Result;

pub const SHININESS: &str = "Shininess 0, 1, 1e4, 1e6; N.H = 0 and negative";
pub const LIGHT_AT_SURFACE: &str = "A light at a shaded point and in the surface plane";
pub const HALF_VECTOR: &str = "L = -V; back faces and two-sided materials";

const MODELS: [(SpecularModel, &str); 2] = [(SpecularModel::BlinnPhong, "Blinn-Phong"), (SpecularModel::Phong, "Phong (V.R)")];

fn eye_camera() -> illume::scene::Camera {
    look_at(DVec3::new(0.0, -1.0, 3.0), DVec3::ZERO, DVec3::Z, 1.0, 0.1)
}

/// A 4 × 4 plane at z = 0 of 8 × 8 cells with one material and one light; the analytic quad.
fn plane(m: illume::scene::Material, light: illume::scene::Light, ambient: f64) -> Result<(Scene, Surface)> {
    let mut b = SceneBuilder::new().ambient(DVec3::splat(ambient)).background(DVec3::new(0.0, 0.0, 1.0));
    let mi = b.material(m);
    let s = grid_quad(&mut b, DVec3::new(-2.0, -2.0, 0.0), DVec3::new(4.0, 0.0, 0.0), DVec3::new(0.0, 4.0, 0.0), 8, mi);
    b.light(light);
    Ok((b.build()?, s))
}

/// Case 4. (a) A plane with a point light at shininess 0, 1, 1e4 and 1e6, both specular models,
/// against the truth. (b) N·H and V·R crossing zero: the plane's vertex normals are the tangent
/// (1, 0, 0), so N·V < 0 on part of it while N·L = 0.2 > 0. (c) The f64 reference at N·H exactly 0.
pub fn shininess(ctx: &Context) -> Result<CaseReport> {
    let mut run = Run::new(ctx, 4, SHININESS);
    let view = view(&eye_camera(), 96);
    // The highlight's peak on a pixel centre, so that even n = 1e6 (a lobe narrower than a pixel) is
    // sampled where f32 matters most.
    let light = light_for_peak_at(&view, 52, 45, 2.0);
    for (model, model_name) in MODELS {
        for n in [0.0, 1.0, 1e4, 1e6] {
            let (scene, surface) = plane(material(1.0, DVec3::splat(0.3), 0.6, n), point_light(light, 1.0, NO_FALLOFF), 0.05)?;
            let gpu = GpuScene::new(ctx, &scene)?;
            let truth = render_truth(&scene, &[surface], &view, model);
            for method in METHODS {
                let out = run.render(&scene, &gpu, &view, method, &RenderOptions { specular: model, ..options() })?;
                let s = stats(&out, &truth, scene.background);
                let quantity = format!("max error, n = {n:e}, {model_name}");
                // f32 computes the base b to a few ulps (δ ≈ 4·2^-24); b^n then has relative error
                // n·δ/b, so for large n the bound grows as ks·n·δ (1e6: ≈ 0.14).
                let bound = 2.0 * STEP + 0.6 * (n * 4.0 * f64::from(f32::EPSILON) / 2.0).min(1.0);
                run.at_most_if(is_per_pixel(method), &name(method), quantity, s.max, bound);
            }
        }
    }

    // (b) Tangent shading normals: N·L = 0.2 everywhere, N·V from +0.5 to −0.5 across the image.
    let l = DVec3::new(0.2, 0.0, (1.0f64 - 0.04).sqrt());
    for (model, model_name) in MODELS {
        for n in [0.0, 1.0] {
            let mut b = SceneBuilder::new().ambient(DVec3::splat(0.05)).background(DVec3::new(0.0, 0.0, 1.0));
            let mi = b.material(material(1.0, DVec3::splat(0.3), 0.6, n));
            grid_with_normals(
                &mut b,
                DVec3::new(-2.0, -2.0, 0.0),
                DVec3::new(4.0, 0.0, 0.0),
                DVec3::new(0.0, 4.0, 0.0),
                8,
                mi,
                |_| DVec3::X,
            );
            b.light(directional_light(-l, 1.0));
            let scene = b.build()?;
            let gpu = GpuScene::new(ctx, &scene)?;
            let truth = mesh_truth(&scene, &view, model, true);
            // f64 base per pixel: where it is within 1e-4 of 0 the f32 and f64 signs may differ, and
            // at n = 0 the term jumps from ks to 0 there, by definition.
            let base: Vec<Option<f64>> = (0..truth.pixels.len())
                .map(|i| {
                    mesh_hit(&scene, &view, i).map(|h| {
                        illume::reference::lighting::specular_base(model, DVec3::X, l, (view.eye() - h.point).normalize())
                    })
                })
                .collect();
            let negative = base.iter().flatten().filter(|&&b| b < 0.0).count();
            run.at_least("reference", format!("pixels with base < 0, n = {n}, {model_name}"), negative as f64, 100.0);
            let near_zero = base.iter().flatten().filter(|&&b| b.abs() <= 1e-4).count();
            run.report("reference", format!("pixels with |base| <= 1e-4 (left out), n = {n}, {model_name}"), near_zero as f64);
            for method in METHODS {
                let out = run.render(&scene, &gpu, &view, method, &RenderOptions { specular: model, ..options() })?;
                let (max, _) = max_error_where(&out.pixels, &truth, |i| base[i].is_some_and(|b| b.abs() > 1e-4));
                let quantity = format!("max error, base crosses 0, n = {n}, {model_name}");
                run.at_most_if(is_per_pixel(method), &name(method), quantity, max, 2.0 * STEP);
            }
        }
    }

    // (c) N·H exactly 0 and exactly negative, in f64: L = (0.6, 0.8, 0), V = (∓0.6, 0.8, 0), N = x.
    let m = material(0.0, DVec3::splat(0.3), 0.6, 0.0);
    let light = directional_light(DVec3::new(-0.6, -0.8, 0.0), 1.0);
    for (v, what) in [(DVec3::new(-0.6, 0.8, 0.0), "N.H = 0"), (DVec3::new(-0.8, 0.6, 0.0), "N.H < 0")] {
        for (model, model_name) in MODELS {
            let c = light_contribution(&light, &m, model, DVec3::ZERO, DVec3::X, v);
            let spec = (c - m.kd * 0.6).abs().max_element();
            run.at_most("reference", format!("specular term at {what}, n = 0, {model_name}"), spec, 0.0);
        }
    }
    run.note("Rule: the specular term counts only where its base (N.H or V.R) is > 0, so pow never sees a base <= 0 (pow(0, 0) and pow(negative, n) are undefined in GLSL); at n = 0 it is ks wherever the base is > 0. The base is clamped to <= 1 and a base of 1 gives 1 for any n (pow(1, inf) is NaN on GPUs).");
    run.note("Plane 4 x 4 at z = 0, 8 x 8 cells; eye (0, -1, 3); point light 2 from the plane, placed so that the highlight's peak is the centre of pixel (52, 45) of 96 x 96; no falloff; kd 0.3, ks 0.6. Flat and Gouraud are not exact for a highlight (see the Gouraud-highlight and tessellation cases): their errors are reported.");
    Ok(run.finish())
}

/// Case 5. A point light (1/d², intensity 1) (a) in the plane of the surface at a mesh vertex, so
/// N·L = 0 for every point and d = 0 exactly at that vertex; (b) 1e-3 above that vertex, where the
/// equation is finite but steep (1/d² up to 1e6).
pub fn light_at_surface(ctx: &Context) -> Result<CaseReport> {
    let mut run = Run::new(ctx, 5, LIGHT_AT_SURFACE);
    let view = view(&eye_camera(), 96);
    let at = DVec3::new(0.5, 0.5, 0.0);
    for (height, what) in [(0.0, "in the plane, at a vertex"), (1e-3, "1e-3 above a vertex")] {
        let (scene, surface) = plane(
            material(1.0, DVec3::splat(0.5), 0.5, 20.0),
            point_light(at + DVec3::Z * height, 1.0, Attenuation::Khr { range: None }),
            0.1,
        )?;
        let gpu = GpuScene::new(ctx, &scene)?;
        let truth = render_truth(&scene, &[surface], &view, SpecularModel::BlinnPhong);
        let near: Vec<bool> =
            (0..truth.pixels.len()).map(|i| mesh_hit(&scene, &view, i).is_some_and(|h| (h.point - at).length() < 0.05)).collect();
        for method in METHODS {
            let out = run.render(&scene, &gpu, &view, method, &options())?;
            let (far, _) = max_error_where(&out.pixels, &truth, |i| !near[i]);
            let peak = out
                .pixels
                .iter()
                .zip(&truth.pixels)
                .filter(|(_, t)| t.is_some())
                .map(|(p, _)| rgb(p).max_element())
                .fold(0.0, f64::max);
            if height == 0.0 {
                // N·L = 0: ambient only, for every method, away from the light (within 0.05 of it the
                // rounding of camera-relative f32 positions decides the sign of N·L).
                run.at_most(&name(method), format!("max error beyond 0.05 of the light, {what}"), far, 2.0 * STEP);
                run.report(&name(method), format!("brightest pixel, {what}"), peak);
            } else if is_per_pixel(method) {
                run.at_most(&name(method), format!("max relative error, {what}"), max_relative_error(&out.pixels, &truth), 1e-3);
            } else {
                run.report(&name(method), format!("max error beyond 0.05 of the light, {what}"), far);
            }
        }
    }
    let m = material(0.0, DVec3::splat(0.5), 0.5, 20.0);
    let light = point_light(at, 1.0, Attenuation::Khr { range: None });
    let c = light_contribution(&light, &m, SpecularModel::BlinnPhong, at, DVec3::Z, DVec3::new(0.0, -0.6, 0.8));
    run.at_most("reference", "contribution of a light at the shaded point (d = 0)", c.max_element(), 0.0);
    run.note("Rule: a point or spot light exactly at the shaded point (d = 0) has no direction and contributes nothing; a light in the surface plane has N.L = 0 and contributes nothing (both bracket terms need N.L > 0).");
    run.note("Gouraud lights the vertex under the light with d = 0 exactly (vertex and light are both exact in f32 camera-relative coordinates).");
    Ok(run.finish())
}

/// Case 6. (a) A directional light shining from behind the plane towards the eye, so L = −V at the
/// image centre and N·L < 0 everywhere: ambient only. (b) The same with the vertex normals pointing
/// away from the viewer, so N·L > 0 and L + V → 0 at the centre. (c) A single-sided plane seen from
/// behind: culled. (d), (e) A two-sided plane seen from behind, lit from the viewer's side and from
/// the far side.
pub fn half_vector_and_facing(ctx: &Context) -> Result<CaseReport> {
    let mut run = Run::new(ctx, 6, HALF_VECTOR);
    let eye = DVec3::new(0.0, 0.0, 3.0);
    // An odd size: the centre pixel's ray is the view axis exactly, so L + V rounds to ~0 there.
    let front = view(&look_at(eye, DVec3::ZERO, DVec3::Y, 1.0, 0.1), 95);
    let origin = DVec3::new(-2.0, -2.0, 0.0);
    let (a, bv) = (DVec3::new(4.0, 0.0, 0.0), DVec3::new(0.0, 4.0, 0.0));
    let backlight = directional_light(DVec3::Z, 1.0); // travels towards the eye: L = −z = −V at the centre

    for flipped in [false, true] {
        let mut b = SceneBuilder::new().ambient(DVec3::splat(0.1)).background(DVec3::new(0.0, 0.0, 1.0));
        let m = b.material(material(1.0, DVec3::splat(0.4), 0.5, 10.0));
        grid_with_normals(&mut b, origin, a, bv, 4, m, |_| if flipped { DVec3::NEG_Z } else { DVec3::Z });
        b.light(backlight.clone());
        let scene = b.build()?;
        let gpu = GpuScene::new(ctx, &scene)?;
        for (model, model_name) in MODELS {
            let truth = mesh_truth(&scene, &front, model, true);
            // |L + V| per pixel: within 1e-3 of 0 the half vector's direction is set by rounding.
            let lv: Vec<f64> = (0..truth.pixels.len())
                .map(|i| mesh_hit(&scene, &front, i).map_or(1.0, |h| (DVec3::NEG_Z + (eye - h.point).normalize()).length()))
                .collect();
            let undefined = lv.iter().filter(|&&x| x < 1e-3).count();
            let what = if flipped { "normals away from the viewer (N.L > 0)" } else { "geometric normals (N.L < 0)" };
            if flipped && model == SpecularModel::BlinnPhong {
                run.report("reference", format!("pixels with |L + V| < 1e-3, {what}"), undefined as f64);
            }
            for method in METHODS {
                let out = run.render(&scene, &gpu, &front, method, &RenderOptions { specular: model, ..options() })?;
                let excluded = flipped && model == SpecularModel::BlinnPhong;
                let (max, _) = max_error_where(&out.pixels, &truth, |i| !excluded || lv[i] >= 1e-3);
                let quantity = format!("max error, L = -V at centre, {what}, {model_name}");
                if is_per_pixel(method) || !flipped {
                    run.at_most(&name(method), quantity, max, 2.0 * STEP);
                } else {
                    run.report(&name(method), quantity, max);
                }
            }
        }
    }

    // (c)–(e): seen from behind (eye below the plane, which faces +z).
    let behind = view(&look_at(DVec3::new(0.0, 0.5, -3.0), DVec3::ZERO, DVec3::Y, 1.0, 0.1), 96);
    for (two_sided, light_side, what) in [
        (false, -1.0, "single-sided, seen from behind"),
        (true, -1.0, "two-sided, lit from the viewer's side"),
        (true, 1.0, "two-sided, lit from the far side"),
    ] {
        let mut b = SceneBuilder::new().ambient(DVec3::splat(0.1)).background(DVec3::new(0.0, 0.0, 1.0));
        let mut mat = material(1.0, DVec3::new(0.7, 0.5, 0.3), 0.0, 1.0);
        mat.two_sided = two_sided;
        let mi = b.material(mat);
        let surface = grid_quad(&mut b, origin, a, bv, 4, mi);
        // light_side −1: the light is below the plane (the viewer's side), travelling up.
        b.light(directional_light(DVec3::new(0.3, 0.2, -light_side), 1.0));
        let scene = b.build()?;
        let gpu = GpuScene::new(ctx, &scene)?;
        let truth = render_truth(&scene, &[surface], &behind, SpecularModel::BlinnPhong);
        for method in METHODS {
            let out = run.render(&scene, &gpu, &behind, method, &options())?;
            if two_sided {
                let s = stats(&out, &truth, scene.background);
                run.at_most(&name(method), format!("max error, {what}"), s.max, 2.0 * STEP);
            } else {
                let shown = covered(&out.pixels, scene.background).iter().filter(|&&c| c).count();
                run.at_most(&name(method), format!("pixels drawn, {what}"), shown as f64, 0.0);
            }
        }
    }
    run.note("Rule: Blinn-Phong's half vector is undefined when L = -V; where |L + V|^2 < 1e-12 the specular term is 0. Close to it (|L + V| < 1e-3) the direction of L + V is rounding noise, so those pixels are left out of the comparison (they are finite). Phong's V.R is defined everywhere.");
    run.note("Rule (glTF): single-sided materials are back-face culled; two-sided materials shade back faces with the normal flipped, so a two-sided surface lit only from its other side gets the ambient term.");
    Ok(run.finish())
}
