//! What every case shares: the run harness (renders, counts NaN/Inf pixels, collects measurements),
//! the scene parts every case uses (from the engine's scene::builtin), image measurements, and an f64 ray caster over a scene's own triangles
//! (the exact answer of Phong interpolation on that mesh, for cases whose normals are not a smooth
//! analytic surface's).

use super::{Bound, CaseReport, Measurement};
use glam::DVec3;
use illume::camera::View;
use illume::compare;
use illume::options::{RenderOptions, Shading, ShadingMethod, SpecularModel};
use illume::reference::lighting::f64 as eq;
use illume::reference::TruthImage;
use illume::renderer::{Context, RenderOutput};
use illume::scene::{Camera, Scene};
use illume::GpuScene;

pub use illume::scene::builtin::{directional_light, grid_with_normals, material, point_light, NO_FALLOFF};
use illume::Result;

/// The four methods, in the order of the report.
pub const METHODS: [ShadingMethod; 4] =
    [ShadingMethod::Flat, ShadingMethod::Gouraud, ShadingMethod::Phong, ShadingMethod::Forward];
/// The per-pixel methods, which evaluate the equation at every pixel (exact wherever it is defined).
pub const PER_PIXEL: [ShadingMethod; 2] = [ShadingMethod::Phong, ShadingMethod::Forward];

/// One 8-bit step: the tolerance of an exact case is two of them (the f32 GPU against the f64 truth).
pub const STEP: f64 = 1.0 / 255.0;

pub fn name(m: ShadingMethod) -> String {
    format!("{m:?}")
}

pub fn is_per_pixel(m: ShadingMethod) -> bool {
    PER_PIXEL.contains(&m)
}

/// A case in progress.
pub struct Run<'a> {
    pub ctx: &'a Context,
    report: CaseReport,
    /// NaN/Inf pixels per method over all of the case's renders.
    non_finite: Vec<(String, usize)>,
}

impl<'a> Run<'a> {
    pub fn new(ctx: &'a Context, id: u32, name: &str) -> Self {
        Run {
            ctx,
            report: CaseReport { id, name: name.into(), measurements: Vec::new(), notes: Vec::new() },
            non_finite: Vec::new(),
        }
    }

    /// Renders with `method` (the other options from `base`) and counts non-finite pixels.
    pub fn render(
        &mut self,
        scene: &Scene,
        gpu: &GpuScene,
        view: &View,
        method: ShadingMethod,
        base: &RenderOptions,
    ) -> Result<RenderOutput> {
        let options = RenderOptions { shading: Shading::All(method), ..base.clone() };
        let out = self.ctx.render(scene, gpu, view, &options)?;
        let bad = out.pixels.iter().filter(|p| p.iter().any(|c| !c.is_finite())).count();
        let key = name(method);
        match self.non_finite.iter_mut().find(|(m, _)| *m == key) {
            Some((_, n)) => *n += bad,
            None => self.non_finite.push((key, bad)),
        }
        Ok(out)
    }

    pub fn measure(&mut self, method: &str, quantity: impl Into<String>, value: f64, bound: Bound) {
        let ok = value.is_finite() && bound.holds(value);
        self.report.measurements.push(Measurement { method: method.into(), quantity: quantity.into(), value, bound, ok });
    }

    pub fn at_most(&mut self, method: &str, quantity: impl Into<String>, value: f64, limit: f64) {
        self.measure(method, quantity, value, Bound::AtMost(limit));
    }

    pub fn at_least(&mut self, method: &str, quantity: impl Into<String>, value: f64, limit: f64) {
        self.measure(method, quantity, value, Bound::AtLeast(limit));
    }

    pub fn report(&mut self, method: &str, quantity: impl Into<String>, value: f64) {
        self.measure(method, quantity, value, Bound::Report);
    }

    /// `value` ≤ `limit` where `asserted` (the methods and conditions a case holds to a bound),
    /// else only reported.
    pub fn at_most_if(&mut self, asserted: bool, method: &str, quantity: impl Into<String>, value: f64, limit: f64) {
        self.measure(method, quantity, value, if asserted { Bound::AtMost(limit) } else { Bound::Report });
    }

    pub fn note(&mut self, text: impl Into<String>) {
        self.report.notes.push(text.into());
    }

    /// Closes the case: one "non-finite pixels" measurement per method rendered, bound 0.
    pub fn finish(mut self) -> CaseReport {
        for (method, n) in std::mem::take(&mut self.non_finite) {
            self.at_most(&method, "NaN/Inf pixels, all renders", n as f64, 0.0);
        }
        self.report
    }
}

pub fn view(camera: &Camera, side: u32) -> View {
    View::new(camera, side, side)
}

pub fn options() -> RenderOptions {
    RenderOptions::default()
}

pub fn rgb(p: &[f32; 4]) -> DVec3 {
    DVec3::new(p[0] as f64, p[1] as f64, p[2] as f64)
}

/// Error of `gpu` against `truth` over the truth's covered pixels (compare::compare).
pub fn stats(gpu: &RenderOutput, truth: &TruthImage, background: DVec3) -> compare::ErrorStats {
    compare::compare(&gpu.pixels, truth, background)
}

/// The largest channel of a per-pixel difference `d` (already |·|), +Inf when any channel is NaN or
/// infinite: `max_element` alone would drop a NaN channel and pass the pixel.
fn max_channel(d: DVec3) -> f64 {
    if d.is_finite() {
        d.max_element()
    } else {
        f64::INFINITY
    }
}

/// Largest per-pixel error relative to the truth's magnitude, |g − t| / max(1, |t|) (max channel),
/// over covered pixels: for images whose values go far beyond 1 (bright lights, overflow).
pub fn max_relative_error(gpu: &[[f32; 4]], truth: &TruthImage) -> f64 {
    gpu.iter()
        .zip(&truth.pixels)
        .filter_map(|(g, t)| t.map(|t| max_channel((rgb(g) - t).abs() / t.abs().max(DVec3::ONE))))
        .fold(0.0, f64::max)
}

/// Largest difference (max channel) between horizontally or vertically adjacent pixels where both are
/// in `mask`.
pub fn max_neighbour_jump(pixels: &[[f32; 4]], width: u32, height: u32, mask: &[bool]) -> f64 {
    let (w, h) = (width as usize, height as usize);
    let mut worst = 0.0f64;
    for y in 0..h {
        for x in 0..w {
            let i = y * w + x;
            if !mask[i] {
                continue;
            }
            for j in [(x + 1 < w).then_some(i + 1), (y + 1 < h).then_some(i + w)].into_iter().flatten() {
                if mask[j] {
                    worst = worst.max(max_channel((rgb(&pixels[i]) - rgb(&pixels[j])).abs()));
                }
            }
        }
    }
    worst
}

/// Error of `gpu` against `truth` at pixels where `keep` holds (covered pixels only): (max, count).
pub fn max_error_where(gpu: &[[f32; 4]], truth: &TruthImage, keep: impl Fn(usize) -> bool) -> (f64, usize) {
    let mut worst = 0.0f64;
    let mut n = 0;
    for (i, (g, t)) in gpu.iter().zip(&truth.pixels).enumerate() {
        if let (Some(t), true) = (t, keep(i)) {
            worst = worst.max(max_channel((rgb(g) - *t).abs()));
            n += 1;
        }
    }
    (worst, n)
}

/// A hit of a pixel's ray on one of the scene's triangles.
#[derive(Clone, Copy, Debug)]
pub struct MeshHit {
    pub point: DVec3,
    /// Barycentric interpolation of the vertex normals (not normalised; zero where they cancel).
    pub interpolated: DVec3,
    /// True when the triangle is seen from behind (then shaded, if two-sided, with flipped normals).
    pub back: bool,
    pub material: u32,
}

/// The nearest triangle of `scene` hit by the ray through pixel `i` (Möller–Trumbore in f64 on the
/// f32 vertex data), honouring back-face culling of single-sided materials and the depth range.
pub fn mesh_hit(scene: &Scene, view: &View, i: usize) -> Option<MeshHit> {
    let (x, y) = ((i % view.width as usize) as u32, (i / view.width as usize) as u32);
    let (o, d) = view.pixel_ray(x, y);
    let forward = view.camera_to_world.transform_vector3(DVec3::NEG_Z).normalize();
    let v = |k: u32| &scene.vertices[k as usize];
    let p = |k: u32| DVec3::from(v(k).position.map(f64::from));
    let n = |k: u32| DVec3::from(v(k).normal.map(f64::from));
    let mut best: Option<(f64, MeshHit)> = None;
    for t in scene.indices.chunks_exact(3) {
        let (a, b, c) = (p(t[0]), p(t[1]), p(t[2]));
        let (e1, e2) = (b - a, c - a);
        let q = d.cross(e2);
        let det = e1.dot(q);
        if det == 0.0 {
            continue;
        }
        let s = o - a;
        let u = s.dot(q) / det;
        let r = s.cross(e1);
        let w = d.dot(r) / det;
        let dist = e2.dot(r) / det;
        if u < 0.0 || w < 0.0 || u + w > 1.0 || dist <= 0.0 {
            continue;
        }
        let material = v(t[0]).material;
        // Counter-clockwise seen from the viewer is the front (glTF): det > 0 for d · (e1 × e2) < 0.
        let back = det < 0.0;
        if back && !scene.materials[material as usize].two_sided {
            continue;
        }
        let point = o + dist * d;
        if !view.in_depth_range((point - view.eye()).dot(forward)) || best.as_ref().is_some_and(|(bd, _)| *bd <= dist) {
            continue;
        }
        let interpolated = (1.0 - u - w) * n(t[0]) + u * n(t[1]) + w * n(t[2]);
        best = Some((dist, MeshHit { point, interpolated, back, material }));
    }
    best.map(|(_, h)| h)
}

/// The exact Phong-interpolation image of `scene`'s own mesh: per pixel the f64 hit, the barycentric
/// vertex normal (renormalised if `renormalise`, flipped on back faces), and the f64 equation.
pub fn mesh_truth(scene: &Scene, view: &View, model: SpecularModel, renormalise: bool) -> TruthImage {
    let eye = view.eye();
    // Lights and materials in the reference's own structs, converted once, not once per pixel.
    let lights: Vec<eq::Light> = scene.lights.iter().map(|l| eq::Light::camera_relative(l, DVec3::ZERO)).collect();
    let materials: Vec<eq::Material> = scene.materials.iter().map(eq::Material::from).collect();
    let pixels = (0..(view.width * view.height) as usize)
        .map(|i| {
            mesh_hit(scene, view, i).map(|h| {
                let mut n = if renormalise { h.interpolated.normalize_or_zero() } else { h.interpolated };
                if h.back {
                    n = -n;
                }
                eq::shade(&lights, &materials[h.material as usize], scene.ambient, model, h.point, n, eye)
            })
        })
        .collect();
    TruthImage { width: view.width, height: view.height, pixels }
}

/// Pixels that show geometry, for methods without a G-buffer: the image differs from the background.
pub fn covered(pixels: &[[f32; 4]], background: DVec3) -> Vec<bool> {
    let bg = background.as_vec3();
    pixels.iter().map(|p| !(p[0] == bg.x && p[1] == bg.y && p[2] == bg.z)).collect()
}

/// Where the ray through pixel (x, y) meets the plane z = 0.
pub fn plane_hit(view: &View, x: u32, y: u32) -> DVec3 {
    let (o, d) = view.pixel_ray(x, y);
    o + (-o.z / d.z) * d
}

/// A light position, `distance` from the plane z = 0's point seen at pixel (x, y), on the mirror
/// direction of the eye there: the highlight's peak (N·H = 1, V·R = 1) falls exactly on that pixel's
/// centre, so a narrow highlight is sampled at its peak instead of missed between pixels.
pub fn light_for_peak_at(view: &View, x: u32, y: u32, distance: f64) -> DVec3 {
    let p = plane_hit(view, x, y);
    let e = view.eye();
    let mirror = DVec3::new(e.x, e.y, -e.z);
    p + (p - mirror).normalize() * distance
}
