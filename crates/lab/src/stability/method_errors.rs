//! Cases 1–3: what the interpolation methods get wrong by design (Gouraud's lost highlight, flat
//! shading's edges), and the mistake illume must not make (interpolated normals left unnormalised).

use super::common::*;
use super::CaseReport;
use glam::DVec3;
use illume::camera::look_at;
use illume::gbuffer_layout::{GBufferLayout, NormalEncoding};
use illume::gpu::interface::material_word;
use illume::options::{RenderOptions, ShadingMethod, SpecularModel};
use illume::reference::render_truth;
use illume::renderer::Context;
use illume::scene::builtin::{grid_quad, uv_sphere};
use illume::scene::SceneBuilder;
use illume::GpuScene;
use illume::Result;

pub const HIGHLIGHT: &str = "Gouraud loses a highlight inside a large triangle";
pub const EDGES: &str = "Flat shading is discontinuous across edges";
pub const RENORMALISE: &str = "Interpolated normals must be renormalised";

/// Tessellations of the Gouraud-highlight case: cells per side of the quad.
const GRIDS: [u32; 7] = [1, 2, 4, 8, 16, 32, 64];

/// Case 1. A 4 × 4 plane, split into n × n cells, with a sharp Blinn-Phong highlight (n = 100) whose
/// peak lies inside a cell for every n (the mirror point (0.18, −0.1) is never a vertex). The truth is
/// the analytic plane. Measured: the fraction of the truth's peak each method loses.
pub fn gouraud_highlight(ctx: &Context) -> Result<CaseReport> {
    let mut run = Run::new(ctx, 1, HIGHLIGHT);
    let camera = look_at(DVec3::new(0.0, -1.0, 3.0), DVec3::ZERO, DVec3::Z, 1.0, 0.1);
    let view = view(&camera, 128);
    let mut losses: Vec<(ShadingMethod, u32, f64)> = Vec::new();
    for n in GRIDS {
        let mut b = SceneBuilder::new().ambient(DVec3::splat(0.05)).background(DVec3::new(0.0, 0.0, 1.0));
        let m = b.material(material(1.0, DVec3::splat(0.2), 0.8, 100.0));
        let surface = grid_quad(&mut b, DVec3::new(-2.0, -2.0, 0.0), DVec3::new(4.0, 0.0, 0.0), DVec3::new(0.0, 4.0, 0.0), n, m);
        b.light(point_light(DVec3::new(0.3, 0.5, 2.0), 1.0, NO_FALLOFF));
        let scene = b.build()?;
        let gpu = GpuScene::new(ctx, &scene)?;
        let truth = render_truth(&scene, &[surface], &view, SpecularModel::BlinnPhong);
        for method in METHODS {
            let out = run.render(&scene, &gpu, &view, method, &options())?;
            let s = stats(&out, &truth, scene.background);
            let lost = s.highlight_loss();
            let quantity = format!("peak lost (fraction), {n}x{n} cells");
            // The same pixel centres as the truth: only f32 rounding separates them.
            run.at_most_if(is_per_pixel(method), &name(method), quantity, lost, 2.0 * STEP / s.truth_peak);
            losses.push((method, n, lost));
        }
    }
    let lost = |m: ShadingMethod, n: u32| losses.iter().find(|l| l.0 == m && l.1 == n).map_or(f64::NAN, |l| l.2);
    let (coarse, fine) = (GRIDS[0], GRIDS[GRIDS.len() - 1]);
    for method in [ShadingMethod::Flat, ShadingMethod::Gouraud] {
        // Measurably wrong: the two-triangle plane loses at least half of the peak …
        run.at_least(&name(method), format!("peak lost, {coarse}x{coarse} cells (must be wrong)"), lost(method, coarse), 0.5);
        // … and refining the mesh recovers most of it.
        run.at_most(
            &name(method),
            format!("peak lost {fine}x{fine} / peak lost {coarse}x{coarse}"),
            lost(method, fine) / lost(method, coarse),
            0.5,
        );
    }
    run.note("Plane z = 0, 4 x 4, n x n cells; point light at (0.3, 0.5, 2), eye at (0, -1, 3); kd 0.2, ks 0.8, shininess 100. Peak lost = 1 - (GPU's brightest pixel / truth's brightest pixel).");
    run.note("Gouraud and flat evaluate the equation only at vertices or centroids, so a highlight between them is lost; Phong and forward evaluate it at every pixel and keep it.");
    Ok(run.finish())
}

/// Case 2. A 24-segment UV sphere under a directional light (diffuse only). Measured: the largest
/// difference between adjacent pixels inside the disc where the sphere faces the camera within 60°
/// (the limb, where the true image itself changes fast and the mesh silhouette differs, is left out).
pub fn flat_edges(ctx: &Context) -> Result<CaseReport> {
    let mut run = Run::new(ctx, 2, EDGES);
    let camera = look_at(DVec3::new(0.0, 0.0, 4.0), DVec3::ZERO, DVec3::Y, 0.7, 0.1);
    let view = view(&camera, 128);
    let mut b = SceneBuilder::new().ambient(DVec3::splat(0.05)).background(DVec3::new(0.0, 0.0, 1.0));
    let m = b.material(material(1.0, DVec3::new(0.8, 0.7, 0.6), 0.0, 1.0));
    let surface = uv_sphere(&mut b, DVec3::ZERO, 1.0, 24, m);
    b.light(directional_light(DVec3::new(-0.5, -0.4, -1.0), 1.0));
    let scene = b.build()?;
    let gpu = GpuScene::new(ctx, &scene)?;
    let truth = render_truth(&scene, &[surface], &view, SpecularModel::BlinnPhong);
    let facing: Vec<bool> = (0..(view.width * view.height) as usize)
        .map(|i| {
            let (x, y) = ((i as u32) % view.width, (i as u32) / view.width);
            let (o, d) = view.pixel_ray(x, y);
            sphere_normal(o, d, DVec3::ZERO, 1.0).is_some_and(|n| n.dot(-d) >= 0.5)
        })
        .collect();
    let truth_pixels: Vec<[f32; 4]> =
        truth.pixels.iter().map(|p| p.map_or([0.0; 4], |c| [c.x as f32, c.y as f32, c.z as f32, 1.0])).collect();
    let truth_jump = max_neighbour_jump(&truth_pixels, view.width, view.height, &facing);
    run.report("reference", "largest neighbour jump, facing disc (truth)", truth_jump);
    for method in METHODS {
        let out = run.render(&scene, &gpu, &view, method, &options())?;
        let mask: Vec<bool> = covered(&out.pixels, scene.background).iter().zip(&facing).map(|(c, f)| *c && *f).collect();
        let jump = max_neighbour_jump(&out.pixels, view.width, view.height, &mask);
        run.report(&name(method), "largest neighbour jump, facing disc", jump);
        if method == ShadingMethod::Flat {
            // Measurably wrong: the step at an edge is several times the surface's own variation.
            run.at_least(&name(method), "largest jump / truth's (must be wrong)", jump / truth_jump, 3.0);
        } else {
            // Continuous: the largest change between neighbours is of the order of the true image's
            // own (C0 interpolation of a 15° mesh bends the gradient, it does not step).
            run.at_most(&name(method), "largest jump / truth's", jump / truth_jump, 1.5);
        }
        let (max, _) = max_error_where(&out.pixels, &truth, |i| mask[i]);
        run.report(&name(method), "max error vs truth, facing disc", max);
    }
    run.note("UV sphere, 24 segments, radius 1, eye at (0, 0, 4); directional light, kd (0.8, 0.7, 0.6), no specular. Jumps are max-channel differences of horizontally or vertically adjacent pixels where the true normal is within 60 degrees of the view ray.");
    run.note("Flat shading gives each triangle one colour, so every edge is a step; Gouraud interpolates vertex colours and Phong vertex normals, both continuous (C0) across edges.");
    Ok(run.finish())
}

/// Outward unit normal where the ray o + t·d first hits the sphere.
pub fn sphere_normal(o: DVec3, d: DVec3, center: DVec3, radius: f64) -> Option<DVec3> {
    let oc = o - center;
    let b = oc.dot(d);
    let disc = b * b - (oc.dot(oc) - radius * radius);
    (disc >= 0.0 && -b - disc.sqrt() > 0.0).then(|| (o + (-b - disc.sqrt()) * d - center) / radius)
}

/// Case 3. One quad (two triangles) whose corner normals lean 54.7° outwards, like a patch of a
/// sphere, lit straight from above (diffuse only). Barycentric interpolation of the corner normals is
/// only 0.577 long at the quad's centre; lit without renormalising, the centre would be 42 % too dark.
/// The truth is the f64 ray cast of the same two triangles with the renormalised interpolated normal.
pub fn renormalisation(ctx: &Context) -> Result<CaseReport> {
    let mut run = Run::new(ctx, 3, RENORMALISE);
    let camera = look_at(DVec3::new(0.0, -0.6, 3.0), DVec3::ZERO, DVec3::Z, 0.8, 0.1);
    let view = view(&camera, 128);
    let mut b = SceneBuilder::new().background(DVec3::new(0.0, 0.0, 1.0));
    let m = b.material(material(0.0, DVec3::new(0.8, 0.7, 0.6), 0.0, 1.0));
    let corners =
        [DVec3::new(-1.0, -1.0, 0.0), DVec3::new(1.0, -1.0, 0.0), DVec3::new(1.0, 1.0, 0.0), DVec3::new(-1.0, 1.0, 0.0)];
    let normals: Vec<DVec3> = corners.iter().map(|c| DVec3::new(c.x, c.y, 1.0).normalize()).collect();
    b.mesh(&corners, &normals, &[0, 1, 2, 0, 2, 3], m);
    b.light(directional_light(DVec3::NEG_Z, 1.0));
    let scene = b.build()?;
    let gpu = GpuScene::new(ctx, &scene)?;
    let truth = mesh_truth(&scene, &view, SpecularModel::BlinnPhong, true);
    let unnormalised = mesh_truth(&scene, &view, SpecularModel::BlinnPhong, false);
    // The pixel whose ray hits nearest the quad's centre, where the interpolated normal is shortest.
    let centre = (0..truth.pixels.len())
        .filter_map(|i| mesh_hit(&scene, &view, i).map(|h| (i, h.point.length())))
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map_or(0, |(i, _)| i);
    let right = truth.pixels[centre].map_or(f64::NAN, |c| c.x);
    let dark = unnormalised.pixels[centre].map_or(f64::NAN, |c| c.x);
    run.report("reference", "centre darkening if not renormalised (fraction)", 1.0 - dark / right);
    for method in METHODS {
        let out = run.render(&scene, &gpu, &view, method, &options())?;
        let darkening = 1.0 - out.pixels[centre][0] as f64 / right;
        if is_per_pixel(method) {
            let s = stats(&out, &truth, scene.background);
            run.at_most(&name(method), "max error vs renormalised truth", s.max, 2.0 * STEP);
            run.at_most(&name(method), "centre darkening (fraction)", darkening, 2.0 * STEP / right);
        } else {
            // Gouraud lights the corners (N·L = 0.577) and interpolates colours: the whole quad is dark
            // by design. Flat uses the face normal (0, 0, 1): exact here.
            run.report(&name(method), "centre darkening (fraction)", darkening);
        }
    }
    // The stored normal itself, in an encoding that keeps xyz as written (RGBA16F; the octahedral
    // default normalises whatever it is given): its length shows that the G-buffer pass renormalised.
    let layout = GBufferLayout { normal: NormalEncoding::F16, ..GBufferLayout::default() };
    let out = run.render(
        &scene,
        &gpu,
        &view,
        ShadingMethod::Phong,
        &RenderOptions { layout, read_gbuffer: illume::options::GBufferRead::Surfaces, ..options() },
    )?;
    // (No G-buffer read back is a failure: NaN is never within a bound.)
    let worst = out.gbuffer.as_ref().map_or(f64::NAN, |g| {
        g.normal
            .iter()
            .zip(&g.material)
            .filter(|(_, w)| material_word::is_geometry(**w))
            .map(|(n, _)| (DVec3::from(n.map(f64::from)).length() - 1.0).abs())
            .fold(0.0, f64::max)
    });
    // RGBA16F components are within 2^-11 relative, so the length within ~1e-3.
    run.at_most("Phong", "max | |N| - 1 | in the G-buffer (F16 xyz normals)", worst, 2e-3);
    run.note("Quad [-1, 1]^2 at z = 0, corner normals normalize(x, y, 1), directional light straight down, kd (0.8, 0.7, 0.6), no specular or ambient. Truth: the f64 hit on the same triangles, barycentric normal, renormalised.");
    run.note("Rule: the G-buffer pass and the forward pass renormalise the interpolated normal per pixel (glsl/gbuffer.frag, raster_color.frag); Gouraud's vertex pass normalises each vertex normal.");
    Ok(run.finish())
}
