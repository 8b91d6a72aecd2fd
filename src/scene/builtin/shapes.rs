//! The shapes built-in scenes are made of, each both as an analytic surface (for the f64 truth) and
//! as a mesh at any tessellation (for the GPU), so the error a method plus a tessellation makes
//! against the real smooth surface can be measured.

use crate::reference::Surface;
use crate::scene::SceneBuilder;
use glam::DVec3;
use std::f64::consts::PI;

/// A UV sphere: `segments` around the equator, `segments / 2` rings pole to pole (at least 3 × 2).
/// Vertex normals are the exact sphere normals; positions lie exactly on the sphere (in f64, then f32).
pub fn uv_sphere(builder: &mut SceneBuilder, center: DVec3, radius: f64, segments: u32, material: u32) -> Surface {
    let seg = segments.max(3);
    let rings = (seg / 2).max(2);
    let mut positions = Vec::new();
    let mut normals = Vec::new();
    for r in 0..=rings {
        let theta = PI * r as f64 / rings as f64; // from +Y (north pole) to −Y
        for s in 0..=seg {
            let phi = 2.0 * PI * s as f64 / seg as f64;
            let n = DVec3::new(theta.sin() * phi.cos(), theta.cos(), -theta.sin() * phi.sin());
            positions.push(center + radius * n);
            normals.push(n);
        }
    }
    let row = seg + 1;
    let mut indices = Vec::new();
    for r in 0..rings {
        for s in 0..seg {
            let (a, b, c, d) = (r * row + s, (r + 1) * row + s, (r + 1) * row + s + 1, r * row + s + 1);
            // Counter-clockwise seen from outside; the pole rows' degenerate halves are skipped.
            if r != 0 {
                indices.extend([a, b, d]);
            }
            if r != rings - 1 {
                indices.extend([d, b, c]);
            }
        }
    }
    builder.mesh(&positions, &normals, &indices, material);
    Surface::Sphere { center, radius, material }
}

/// The vertices and triangles of `origin + u·a + v·b` split into `n × n` cells (2n² triangles,
/// counter-clockwise seen from a × b).
pub fn grid(origin: DVec3, a: DVec3, b: DVec3, n: u32) -> (Vec<DVec3>, Vec<u32>) {
    let n = n.max(1);
    let mut positions = Vec::new();
    for j in 0..=n {
        for i in 0..=n {
            positions.push(origin + a * (i as f64 / n as f64) + b * (j as f64 / n as f64));
        }
    }
    let mut indices = Vec::new();
    for j in 0..n {
        for i in 0..n {
            let k = j * (n + 1) + i;
            indices.extend([k, k + 1, k + n + 2, k, k + n + 2, k + n + 1]);
        }
    }
    (positions, indices)
}

/// The grid of [`grid`] as a mesh whose vertex normals are `normal(position)` instead of the
/// plane's: for scenes about normals that disagree with the geometry.
pub fn grid_with_normals(
    builder: &mut SceneBuilder,
    origin: DVec3,
    a: DVec3,
    b: DVec3,
    n: u32,
    material: u32,
    mut normal: impl FnMut(DVec3) -> DVec3,
) {
    let (positions, indices) = grid(origin, a, b, n);
    let normals: Vec<DVec3> = positions.iter().map(|&p| normal(p)).collect();
    builder.mesh(&positions, &normals, &indices, material);
}

/// A flat quad `origin + u·a + v·b` split into `n × n` cells (2n² triangles), normal a × b.
pub fn grid_quad(builder: &mut SceneBuilder, origin: DVec3, a: DVec3, b: DVec3, n: u32, material: u32) -> Surface {
    let (positions, indices) = grid(origin, a, b, n);
    let normals = vec![a.cross(b).normalize(); positions.len()];
    builder.mesh(&positions, &normals, &indices, material);
    Surface::Quad { origin, a, b, material }
}
