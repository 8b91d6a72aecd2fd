//! The truth renderer: casts one f64 ray per pixel centre (the same rays the rasteriser samples, see
//! camera.rs) against analytic surfaces and evaluates the lighting equation with the exact position
//! and normal. Threads with rayon, one row per task.

use super::lighting::f64 as eq;
use crate::camera::View;
use crate::options::SpecularModel;
use crate::scene::Scene;
use glam::DVec3;
use rayon::prelude::*;

/// An analytic surface with its material (index into the scene's materials).
#[derive(Clone, Copy, Debug)]
pub enum Surface {
    /// The parallelogram origin + u·a + v·b, u, v ∈ [0, 1], front face towards a × b.
    Quad {
        origin: DVec3,
        a: DVec3,
        b: DVec3,
        material: u32,
    },
    Sphere {
        center: DVec3,
        radius: f64,
        material: u32,
    },
}

impl Surface {
    /// Nearest hit along the ray with t > 0: (t, outward unit normal, material).
    fn intersect(&self, o: DVec3, d: DVec3) -> Option<(f64, DVec3, u32)> {
        match *self {
            Surface::Quad { origin, a, b, material } => {
                let n = a.cross(b);
                let denom = n.dot(d);
                if denom == 0.0 {
                    return None;
                }
                let t = n.dot(origin - o) / denom;
                if t <= 0.0 {
                    return None;
                }
                // Solve p − origin = u·a + v·b in the plane (via the dual basis).
                let rel = o + t * d - origin;
                let nn = n.dot(n);
                let u = rel.cross(b).dot(n) / nn;
                let v = a.cross(rel).dot(n) / nn;
                ((0.0..=1.0).contains(&u) && (0.0..=1.0).contains(&v)).then(|| (t, n.normalize(), material))
            }
            Surface::Sphere { center, radius, material } => {
                let oc = o - center;
                let half_b = oc.dot(d);
                let c = oc.dot(oc) - radius * radius;
                let disc = half_b * half_b - c;
                if disc < 0.0 {
                    return None;
                }
                let s = disc.sqrt();
                let t = if -half_b - s > 0.0 { -half_b - s } else { -half_b + s };
                (t > 0.0).then(|| (t, (o + t * d - center) / radius, material))
            }
        }
    }
}

pub struct TruthImage {
    pub width: u32,
    pub height: u32,
    /// Linear RGB per pixel; None where no surface is hit.
    pub pixels: Vec<Option<DVec3>>,
}

/// Renders the exact image of `surfaces` lit by `scene`'s lights, ambient and materials.
/// Single-sided surfaces seen from behind are culled (as glTF and the rasteriser do); two-sided ones
/// are shaded with the normal flipped.
pub fn render_truth(scene: &Scene, surfaces: &[Surface], view: &View, model: SpecularModel) -> TruthImage {
    let eye = view.eye();
    // World-space lights and materials in the reference's own structs, converted once.
    let lights: Vec<eq::Light> = scene.lights.iter().map(|l| eq::Light::camera_relative(l, DVec3::ZERO)).collect();
    let materials: Vec<eq::Material> = scene.materials.iter().map(eq::Material::from).collect();
    let rows: Vec<Vec<Option<DVec3>>> = (0..view.height)
        .into_par_iter()
        .map(|y| {
            (0..view.width)
                .map(|x| {
                    let (o, d) = view.pixel_ray(x, y);
                    let forward = view.camera_to_world.transform_vector3(DVec3::NEG_Z).normalize();
                    let hit = surfaces
                        .iter()
                        .filter_map(|s| s.intersect(o, d))
                        .filter(|&(t, n, m)| {
                            let depth = (o + t * d - eye).dot(forward);
                            view.in_depth_range(depth) && (n.dot(d) < 0.0 || scene.materials[m as usize].two_sided)
                        })
                        .min_by(|a, b| a.0.total_cmp(&b.0));
                    hit.map(|(t, n, m)| {
                        let p = o + t * d;
                        let n = if n.dot(d) > 0.0 { -n } else { n };
                        eq::shade(&lights, &materials[m as usize], scene.ambient, model, p, n, eye)
                    })
                })
                .collect()
        })
        .collect();
    TruthImage { width: view.width, height: view.height, pixels: rows.into_iter().flatten().collect() }
}
