//! Cases 7 and 9: broken geometry (zero-length, partly zero and missing normals; zero-area
//! triangles) and geometry where f32 runs out (scenes far from the origin, tiny scenes).

use super::common::*;
use super::CaseReport;
use glam::DVec3;
use illume::camera::look_at;
use illume::compare::max_abs_diff;
use illume::gbuffer_layout::{GBufferLayout, PositionEncoding};
use illume::gpu::interface::material_word;
use illume::options::{RenderOptions, ShadingMethod, SpecularModel};
use illume::reference::{render_truth, Surface};
use illume::renderer::Context;
use illume::scene::builtin::grid_quad;
use illume::scene::{Scene, SceneBuilder};
use illume::GpuScene;
use illume::{Error, Result};
use std::path::{Path, PathBuf};

pub const DEGENERATE: &str = "Zero-length and missing normals; zero-area triangles";
pub const PRECISION: &str = "Far (1e4-1e6) and tiny (1e-4) scenes: position precision";

fn lit_plane_builder() -> (SceneBuilder, u32) {
    let mut b = SceneBuilder::new().ambient(DVec3::splat(0.1)).background(DVec3::new(0.0, 0.0, 1.0));
    let m = b.material(material(1.0, DVec3::new(0.6, 0.5, 0.4), 0.4, 20.0));
    b.light(point_light(DVec3::new(0.3, 0.5, 1.5), 1.0, NO_FALLOFF));
    (b, m)
}

const ORIGIN: DVec3 = DVec3::new(-2.0, -2.0, 0.0);
const A: DVec3 = DVec3::new(4.0, 0.0, 0.0);
const B: DVec3 = DVec3::new(0.0, 4.0, 0.0);

/// Case 7. A lit 4 × 4 plane (point light with a highlight) whose vertex normals are (a) all zero,
/// (b) zero at every other vertex, (c) absent from the glTF file; (d) the plane with zero-area
/// triangles (a repeated index, three collinear vertices, three coincident vertices) drawn first.
pub fn normals_and_degenerate(ctx: &Context) -> Result<CaseReport> {
    let mut run = Run::new(ctx, 7, DEGENERATE);
    let view = view(&look_at(DVec3::new(0.0, -1.0, 3.0), DVec3::ZERO, DVec3::Z, 1.0, 0.1), 96);
    for (every, what) in [(1usize, "all vertex normals zero"), (2, "every other vertex normal zero")] {
        let (mut b, m) = lit_plane_builder();
        let mut k = 0usize;
        grid_with_normals(&mut b, ORIGIN, A, B, 4, m, |_| {
            k += 1;
            if (k - 1).is_multiple_of(every) {
                DVec3::ZERO
            } else {
                DVec3::Z
            }
        });
        let scene = b.build()?;
        let gpu = GpuScene::new(ctx, &scene)?;
        let truth = mesh_truth(&scene, &view, SpecularModel::BlinnPhong, true);
        // Where the interpolated normal is nonzero but shorter than 1e-3 (next to an edge between two
        // zero normals), whether f32 interpolation gives exactly zero is rounding: left out, counted.
        let short: Vec<bool> = (0..truth.pixels.len())
            .map(|i| mesh_hit(&scene, &view, i).is_some_and(|h| h.interpolated != DVec3::ZERO && h.interpolated.length() < 1e-3))
            .collect();
        run.report(
            "reference",
            format!("pixels with 0 < |interpolated normal| < 1e-3, {what}"),
            short.iter().filter(|&&s| s).count() as f64,
        );
        for method in METHODS {
            let out = run.render(&scene, &gpu, &view, method, &options())?;
            let (max, _) = max_error_where(&out.pixels, &truth, |i| !short[i]);
            let quantity = format!("max error vs rule, {what}");
            // Flat uses the face normal, which exists; Gouraud, with some vertices unlit, is only
            // measured when every vertex is (un)lit alike.
            run.at_most_if(
                is_per_pixel(method) || (method == ShadingMethod::Gouraud && every == 1),
                &name(method),
                quantity,
                max,
                2.0 * STEP,
            );
        }
    }

    // (c) A glTF quad without NORMAL: the loader gives every triangle its face normal.
    let dir = tempfile::tempdir().map_err(|e| Error::Options(format!("temporary directory: {e}")))?;
    let mut scene = illume::scene::load(&write_quad_without_normals(dir.path())?)?;
    let (template, _) = lit_plane_builder();
    let lit = template.build()?;
    scene.materials = lit.materials;
    scene.lights = lit.lights;
    scene.ambient = lit.ambient;
    scene.background = lit.background;
    let worst_normal =
        scene.vertices.iter().map(|v| (DVec3::from(v.normal.map(f64::from)) - DVec3::Z).length()).fold(0.0, f64::max);
    run.at_most("reference", "loader's normals vs face normal, missing NORMAL", worst_normal, 1e-7);
    let gpu = GpuScene::new(ctx, &scene)?;
    let truth =
        render_truth(&scene, &[Surface::Quad { origin: ORIGIN, a: A, b: B, material: 0 }], &view, SpecularModel::BlinnPhong);
    for method in METHODS {
        let out = run.render(&scene, &gpu, &view, method, &options())?;
        let s = stats(&out, &truth, scene.background);
        run.at_most_if(is_per_pixel(method), &name(method), "max error vs truth, missing NORMAL", s.max, 2.0 * STEP);
    }

    // (d) Zero-area triangles before the real ones (so flat's gl_PrimitiveID indexing is exercised):
    // a repeated index, three collinear vertices, three coincident vertices, one index three times.
    let (mut b, m) = lit_plane_builder();
    grid_quad(&mut b, ORIGIN, A, B, 4, m);
    let clean = b.build()?;
    let (mut b, m) = lit_plane_builder();
    let (row, q) = ([-2.0, -1.0, 0.0].map(|x| DVec3::new(x, -2.0, 0.0)), DVec3::new(0.25, 0.25, 0.0));
    let positions = [row[0], row[1], row[2], q, q, q];
    b.mesh(&positions, &[DVec3::Z; 6], &[0, 0, 1, 0, 1, 2, 3, 4, 5, 2, 2, 2], m);
    grid_quad(&mut b, ORIGIN, A, B, 4, m);
    let broken = b.build()?;
    let (gpu_clean, gpu_broken) = (GpuScene::new(ctx, &clean)?, GpuScene::new(ctx, &broken)?);
    for method in METHODS {
        let a = run.render(&clean, &gpu_clean, &view, method, &options())?;
        let b = run.render(&broken, &gpu_broken, &view, method, &options())?;
        run.at_most(
            &name(method),
            "max difference made by 4 zero-area triangles",
            f64::from(max_abs_diff(&a.pixels, &b.pixels, 3)),
            0.0,
        );
    }
    run.note("Rule: a zero vertex normal means 'no usable normal'. Phong and forward give a pixel whose interpolated normal is zero the ambient term only; where it is merely short they renormalise it. Gouraud gives such a vertex the ambient term. Flat shading uses the face normal from the positions, so vertex normals never matter to it.");
    run.note("Rule: a primitive without NORMAL gets per-triangle face normals from the loader (src/scene/meshes.rs). A zero-area triangle covers no pixel; flat shading gives it the ambient term (its face normal is zero) and it changes nothing in the image.");
    Ok(run.finish())
}

/// A 4 × 4 quad with POSITION and indices only, as `<dir>/quad.gltf` + `quad.bin`.
fn write_quad_without_normals(dir: &Path) -> Result<PathBuf> {
    let positions: [[f32; 3]; 4] = [[-2.0, -2.0, 0.0], [2.0, -2.0, 0.0], [2.0, 2.0, 0.0], [-2.0, 2.0, 0.0]];
    let indices: [u32; 6] = [0, 1, 2, 0, 2, 3];
    let mut bin: Vec<u8> = positions.iter().flatten().flat_map(|x| x.to_le_bytes()).collect();
    bin.extend(indices.iter().flat_map(|i| i.to_le_bytes()));
    let json = serde_json::json!({
        "asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3", "min": [-2.0, -2.0, 0.0], "max": [2.0, 2.0, 0.0]},
            {"bufferView": 1, "componentType": 5125, "count": 6, "type": "SCALAR"}
        ],
        "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 48}, {"buffer": 0, "byteOffset": 48, "byteLength": 24}],
        "buffers": [{"byteLength": bin.len(), "uri": "quad.bin"}]
    });
    let io = |e: std::io::Error| Error::Options(format!("writing the test glTF: {e}"));
    std::fs::write(dir.join("quad.bin"), &bin).map_err(io)?;
    let path = dir.join("quad.gltf");
    std::fs::write(&path, json.to_string()).map_err(io)?;
    Ok(path)
}

/// Unit in the last place of an f32 of magnitude `x`.
fn ulp_f32(x: f64) -> f64 {
    let x = (x.abs() as f32).max(f32::MIN_POSITIVE);
    (f32::from_bits(x.to_bits() + 1) - x) as f64
}

/// One copy of the local scene, turned by a fixed rotation (so that rounding of coordinates moves
/// the plane along its normal, not only within it), scaled by `scale` and placed at `offset`: a 2 × 2
/// plane of 4 × 4 cells, a point light 1.5 above it, the eye 2.7 away. Returns the scene, the plane's
/// point and unit normal, the analytic quad and the camera, all in f64 world coordinates (the mesh
/// is rounded to f32 like any scene).
fn placed(offset: DVec3, scale: f64) -> Result<(Scene, (DVec3, DVec3), Surface, illume::scene::Camera)> {
    let turn = glam::DQuat::from_axis_angle(DVec3::new(1.0, 2.0, 3.0).normalize(), 0.7);
    let w = |p: DVec3| offset + scale * (turn * p);
    let mut b = SceneBuilder::new().ambient(DVec3::splat(0.05)).background(DVec3::new(0.0, 0.0, 1.0));
    let m = b.material(material(1.0, DVec3::new(0.5, 0.45, 0.4), 0.5, 20.0));
    let (origin, a, bv) =
        (w(DVec3::new(-1.0, -1.0, 0.0)), turn * DVec3::new(2.0, 0.0, 0.0) * scale, turn * DVec3::new(0.0, 2.0, 0.0) * scale);
    let surface = grid_quad(&mut b, origin, a, bv, 4, m);
    b.light(point_light(w(DVec3::new(0.3, 0.4, 1.5)), 1.0, NO_FALLOFF));
    let camera = look_at(w(DVec3::new(0.0, -1.2, 2.5)), w(DVec3::ZERO), turn * DVec3::Z, 0.9, 0.1 * scale);
    Ok((b.build()?, (w(DVec3::ZERO), turn * DVec3::Z), surface, camera))
}

/// Case 9. The same small scene at the origin, 1e4, 1e5 and 1e6 away from it, and scaled by 1e-4.
/// Measured: the G-buffer's camera-relative positions against the exact ones (F32, F16 and depth
/// position encodings), and every method's colour error, against the intended (f64) geometry.
pub fn position_precision(ctx: &Context) -> Result<CaseReport> {
    let mut run = Run::new(ctx, 9, PRECISION);
    // Offsets with fractional parts, so that neither the vertices nor the eye are exact in f32.
    let far = |d: f64| DVec3::new(1.0, 0.7, 0.3) * d + DVec3::new(0.123, 0.456, 0.789);
    let configs = [
        ("at the origin", DVec3::ZERO, 1.0),
        ("1e4 away", far(1e4), 1.0),
        ("1e5 away", far(1e5), 1.0),
        ("1e6 away", far(1e6), 1.0),
        ("scaled by 1e-4", DVec3::ZERO, 1e-4),
    ];
    for (what, offset, scale) in configs {
        let (scene, (plane_point, normal), surface, camera) = placed(offset, scale)?;
        let view = view(&camera, 96);
        let gpu = GpuScene::new(ctx, &scene)?;
        let truth = render_truth(&scene, &[surface], &view, SpecularModel::BlinnPhong);
        // f32 rounding of world-space vertices and of the eye: each ≤ ½ ulp per coordinate.
        let quantum = ulp_f32(offset.abs().max_element() + 2.0 * scale);
        run.report("reference", format!("f32 ulp of world coordinates, {what}"), quantum);
        let eye = view.eye();
        let exact: Vec<Option<DVec3>> = (0..truth.pixels.len())
            .map(|i| {
                let (o, d) = view.pixel_ray((i as u32) % view.width, (i as u32) / view.width);
                let t = normal.dot(plane_point - o) / normal.dot(d);
                truth.pixels[i].map(|_| o + t * d - eye)
            })
            .collect();
        for method in METHODS {
            let layouts: &[PositionEncoding] = if method == ShadingMethod::Phong {
                &[PositionEncoding::F32, PositionEncoding::F16, PositionEncoding::Depth]
            } else {
                &[PositionEncoding::F32]
            };
            for &encoding in layouts {
                let layout = GBufferLayout { position: encoding, ..GBufferLayout::default() };
                let out = run.render(
                    &scene,
                    &gpu,
                    &view,
                    method,
                    &RenderOptions { layout, read_gbuffer: illume::options::GBufferRead::Surfaces, ..options() },
                )?;
                // Rounded vertices also move the quad's edges: pixels on one side of an edge in the
                // truth and the other on the GPU are counted, and left out of both errors below.
                let shown = covered(&out.pixels, scene.background);
                let (colour, _) = max_error_where(&out.pixels, &truth, |i| shown[i]);
                let label =
                    if method == ShadingMethod::Phong { format!("{what}, positions {encoding:?}") } else { what.to_string() };
                if method == ShadingMethod::Phong {
                    // No G-buffer read back is a failure: NaN is never within a bound.
                    let (mut abs, mut dist) = if out.gbuffer.is_some() { (0.0f64, 0.0f64) } else { (f64::NAN, 1.0) };
                    if let Some(g) = &out.gbuffer {
                        for ((p, e), w) in g.position.iter().zip(&exact).zip(&g.material) {
                            if let (Some(e), true) = (e, material_word::is_geometry(*w)) {
                                abs = abs.max((DVec3::from(p.map(f64::from)) - *e).length());
                                dist = dist.max(e.length());
                            }
                        }
                    }
                    // Rounded vertices and eye (≤ √3·ulp together, stretched up to 2× along rays at
                    // this camera's ≥ 30° incidence) plus the storage format's relative precision.
                    // (Depth: f32 view depth, the position rebuilt on the pixel ray: as F32.)
                    let storage = if encoding == PositionEncoding::F16 { 2f64.powi(-11) } else { 2f64.powi(-22) };
                    run.at_most(
                        "Phong",
                        format!("G-buffer position error / distance, {label}"),
                        abs / dist,
                        (4.0 * quantum) / dist + 2.0 * storage,
                    );
                    run.report("Phong", format!("G-buffer position error (world units), {label}"), abs);
                }
                if encoding == PositionEncoding::F32 {
                    let differing = truth.pixels.iter().zip(&shown).filter(|(t, c)| t.is_some() != **c).count();
                    run.report(
                        &name(method),
                        format!("edge pixels covered by only one of truth and GPU, {what}"),
                        differing as f64,
                    );
                }
                let quantity = format!("max colour error, {label}");
                let exact_geometry = quantum <= 1e-3 * scale;
                run.at_most_if(
                    is_per_pixel(method) && exact_geometry && encoding != PositionEncoding::F16,
                    &name(method),
                    quantity,
                    colour,
                    2.0 * STEP,
                );
            }
        }
    }
    run.note("Positions are camera-relative in the G-buffer and lights are made camera-relative on the host in f64, so precision depends on distances, not on where the scene is; but vertices are stored as f32 world coordinates and the eye is subtracted in f32 in the vertex shader, so a scene 1e6 from the origin is quantised to 1/16 unit (1e5: 1/128). That error is the G-buffer position error reported here, and the colour errors follow from it.");
    run.note("Colour errors are asserted for the per-pixel methods with F32 or Depth positions while the world quantum is <= 1e-3 of the scene's size; beyond that they are reported. F16 positions keep ~11 bits: relative error <= 2^-11 of the distance to the eye; Depth stores the f32 view depth and rebuilds the position on the pixel ray (the G-buffer error shown is of the host's f64 rebuild from the stored depth).");
    Ok(run.finish())
}
