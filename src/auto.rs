//! `--shading auto`: per mesh, the cheapest method (flat, then Gouraud, then Phong) whose estimated
//! error is under the tolerance.
//!
//! The estimate is a measurement on the CPU (f64 reference equation, same lights and view): on a
//! sample of each mesh's triangles, at points inside each triangle, compare what the method would
//! show with what per-pixel Phong interpolation shows at the same point —
//!   flat:    the equation once at the centroid with the face normal;
//!   Gouraud: the equation at the three vertices, interpolated barycentrically;
//!   Phong:   the equation at the point with the interpolated, renormalised normal.
//! Sample points: the centroid, the edge midpoints, three inner points, and for every light the
//! point of the triangle's plane where its mirror highlight peaks, when it falls inside the triangle
//! (the case Gouraud is known to miss). The largest difference, in 1/255 units, is the estimate.
//! It is an estimate: a highlight narrower than the sample spacing and away from the mirror point can
//! escape it; the chart and the stability suite measure the methods exactly against the truth.

use crate::camera::View;
use crate::options::{Named, Shading, ShadingMethod, SpecularModel};
use crate::reference::lighting::f64 as eq;
use crate::scene::{MeshRange, Scene};
use glam::DVec3;
use rayon::prelude::*;

/// What `--explain` prints for one mesh.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Choice {
    pub mesh: String,
    pub method: ShadingMethod,
    /// Estimated max error vs per-pixel Phong, in 1/255 units.
    pub flat_error: f64,
    pub gouraud_error: f64,
    pub reason: String,
}

/// Pixel-light evaluations the estimate may spend per mesh (it samples fewer triangles above this).
const BUDGET: usize = 4_000_000;

struct Ctx<'a> {
    lights: Vec<eq::Light>,
    materials: Vec<eq::Material>,
    two_sided: Vec<bool>,
    ambient: DVec3,
    eye: DVec3,
    model: SpecularModel,
    scene: &'a Scene,
}

impl Ctx<'_> {
    fn shade(&self, material: u32, p: DVec3, n: DVec3) -> DVec3 {
        eq::shade(&self.lights, &self.materials[material as usize], self.ambient, self.model, p, n, self.eye)
    }

    /// (flat error, Gouraud error) of one triangle, in linear units; None if it faces away and is culled.
    fn triangle_errors(&self, t: [u32; 3]) -> Option<(f64, f64)> {
        let v = t.map(|i| self.scene.vertices[i as usize]);
        let p = v.map(|v| DVec3::from(v.position.map(f64::from)));
        let mut n = v.map(|v| DVec3::from(v.normal.map(f64::from)));
        let material = v[0].material;
        let face = (p[1] - p[0]).cross(p[2] - p[0]);
        let centroid = (p[0] + p[1] + p[2]) / 3.0;
        let mut face_n = face.normalize_or_zero();
        if face_n.dot(self.eye - centroid) < 0.0 {
            if !self.two_sided[material as usize] {
                return None;
            }
            face_n = -face_n;
            n = n.map(|n| -n);
        }
        let flat = self.shade(material, centroid, face_n);
        let at_vertices = [0, 1, 2].map(|i| self.shade(material, p[i], n[i]));
        let mut samples: Vec<[f64; 3]> = vec![
            [1.0 / 3.0; 3],
            [0.5, 0.5, 0.0],
            [0.0, 0.5, 0.5],
            [0.5, 0.0, 0.5],
            [0.6, 0.2, 0.2],
            [0.2, 0.6, 0.2],
            [0.2, 0.2, 0.6],
        ];
        samples.extend(self.lights.iter().filter_map(|l| mirror_point(l, p, face_n, self.eye)));
        let (mut flat_err, mut gouraud_err) = (0.0f64, 0.0f64);
        for b in samples {
            let point = b[0] * p[0] + b[1] * p[1] + b[2] * p[2];
            let normal = (b[0] * n[0] + b[1] * n[1] + b[2] * n[2]).normalize_or_zero();
            let phong = self.shade(material, point, normal);
            let gouraud = b[0] * at_vertices[0] + b[1] * at_vertices[1] + b[2] * at_vertices[2];
            flat_err = flat_err.max((flat - phong).abs().max_element());
            gouraud_err = gouraud_err.max((gouraud - phong).abs().max_element());
        }
        Some((flat_err, gouraud_err))
    }
}

/// Barycentric coordinates of where `light`'s mirror highlight peaks on the triangle's plane, if
/// inside the triangle: the plane point whose reflection of the eye ray points at the light.
fn mirror_point(light: &eq::Light, p: [DVec3; 3], n: DVec3, eye: DVec3) -> Option<[f64; 3]> {
    let point = match light.kind {
        eq::Kind::Directional => {
            // V = reflect(L): the eye ray travelling along −reflect(L) hits the plane there.
            let l = -light.direction;
            let r = 2.0 * l.dot(n) * n - l;
            let denom = (-r).dot(n);
            if denom >= 0.0 {
                return None;
            }
            eye + (-r) * ((p[0] - eye).dot(n) / denom)
        }
        _ => {
            // The segment from the light to the eye's mirror image crosses the plane at the peak.
            let mirrored = eye - 2.0 * (eye - p[0]).dot(n) * n;
            let (a, b) = ((light.position - p[0]).dot(n), (mirrored - p[0]).dot(n));
            if a * b >= 0.0 {
                return None;
            }
            light.position + (mirrored - light.position) * (a / (a - b))
        }
    };
    // Barycentric coordinates of `point` (in the plane) with respect to the triangle.
    let (e0, e1, d) = (p[1] - p[0], p[2] - p[0], point - p[0]);
    let (d00, d01, d11, d20, d21) = (e0.dot(e0), e0.dot(e1), e1.dot(e1), d.dot(e0), d.dot(e1));
    let denom = d00 * d11 - d01 * d01;
    if denom <= 0.0 {
        return None;
    }
    let (v, w) = ((d11 * d20 - d01 * d21) / denom, (d00 * d21 - d01 * d20) / denom);
    let u = 1.0 - v - w;
    (u >= 0.0 && v >= 0.0 && w >= 0.0).then_some([u, v, w])
}

/// Chooses a method for each of `meshes`.
pub fn choose(scene: &Scene, meshes: &[MeshRange], view: &View, specular: SpecularModel, tolerance: f64) -> Vec<Choice> {
    let ctx = Ctx {
        lights: scene.lights.iter().map(|l| eq::Light::camera_relative(l, DVec3::ZERO)).collect(),
        materials: scene.materials.iter().map(eq::Material::from).collect(),
        two_sided: scene.materials.iter().map(|m| m.two_sided).collect(),
        ambient: scene.ambient,
        eye: view.eye(),
        model: specular,
        scene,
    };
    meshes
        .iter()
        .map(|m| {
            if let Some(why) = varies_within_triangles(scene, m) {
                let reason = format!("phong: {why} (flat and Gouraud draw the material's factors only)");
                // Not estimated: flat and Gouraud cannot draw what varies, so their error is unbounded.
                let (flat_error, gouraud_error) = (f64::INFINITY, f64::INFINITY);
                return Choice { mesh: m.name.clone(), method: ShadingMethod::Phong, flat_error, gouraud_error, reason };
            }
            let triangles = (m.index_count / 3) as usize;
            let per_triangle = (8 + scene.lights.len()) * (scene.lights.len().max(1)) * 5;
            let stride = (triangles * per_triangle / BUDGET).max(1);
            let (flat, gouraud) = (0..triangles)
                .into_par_iter()
                .step_by(stride)
                .filter_map(|t| {
                    let i = (m.first_index as usize) + 3 * t;
                    ctx.triangle_errors([scene.indices[i], scene.indices[i + 1], scene.indices[i + 2]])
                })
                .reduce(|| (0.0, 0.0), |a, b| (a.0.max(b.0), a.1.max(b.1)));
            let (flat, gouraud) = (flat * 255.0, gouraud * 255.0);
            let sampled = if stride > 1 { format!(", every {stride}th triangle sampled") } else { String::new() };
            let (method, reason) = if flat <= tolerance {
                (
                    ShadingMethod::Flat,
                    format!("flat: est. {flat:.2}/255 ≤ {tolerance}/255 (one value per triangle suffices){sampled}"),
                )
            } else if gouraud <= tolerance {
                (
                    ShadingMethod::Gouraud,
                    format!("gouraud: est. {gouraud:.2}/255 ≤ {tolerance}/255, flat est. {flat:.2}/255 too high{sampled}"),
                )
            } else {
                (
                    ShadingMethod::Phong,
                    format!("phong: flat est. {flat:.2}/255 and gouraud est. {gouraud:.2}/255 exceed {tolerance}/255{sampled}"),
                )
            };
            Choice { mesh: m.name.clone(), method, flat_error: flat, gouraud_error: gouraud, reason }
        })
        .collect()
}

/// The warning for meshes that `shading` draws flat or Gouraud although their materials have
/// textures: those methods light per vertex or per triangle with the material's factors (and
/// COLOR_0), so the image is not what the file shows (docs/materials.md). None where there are none
/// (always for auto, which draws textured meshes per pixel).
pub fn unapplied_inputs(scene: &Scene, shading: &Shading) -> Option<String> {
    let method = |i: usize| match shading {
        Shading::All(m) => Some(*m),
        Shading::Plan(plan) => plan.get(i).copied(),
        Shading::Auto { .. } => None,
    };
    let lost: Vec<(usize, ShadingMethod)> = (0..scene.meshes.len())
        .filter_map(|i| {
            let m = method(i).filter(|m| matches!(m, ShadingMethod::Flat | ShadingMethod::Gouraud))?;
            let inputs = &scene.mesh_material(&scene.meshes[i])?.inputs;
            // Blended meshes are drawn forward, per pixel, whatever the method.
            (inputs.has_textures() && inputs.alpha_mode != crate::scene::AlphaMode::Blend).then_some((i, m))
        })
        .collect();
    let (i, m) = *lost.first()?;
    let more = if lost.len() > 1 { format!(" and {} more meshes", lost.len() - 1) } else { String::new() };
    Some(format!(
        "mesh '{}' (its material has textures){more}: drawn with {} shading, which does not apply textures; --shading phong, forward or auto does",
        scene.meshes[i].name,
        m.name()
    ))
}

/// Why a mesh's look varies within its triangles in ways only per-pixel shading draws (docs/materials.md):
/// its material's textures, or vertex colours.
fn varies_within_triangles(scene: &Scene, m: &MeshRange) -> Option<&'static str> {
    let first = m.first_vertex as usize;
    if scene.mesh_material(m)?.inputs.has_textures() {
        return Some("its material has textures");
    }
    let surface = scene.surface.get(first..first + m.vertex_count as usize)?;
    surface.iter().any(|v| v.color != [1.0; 4]).then_some("it has vertex colours")
}
