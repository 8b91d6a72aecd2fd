//! How well tiled culling fits a frame: the mean length of the 16×16 tiles' light lists (as
//! glsl/tile_culling.comp builds them with light_culling.glsl's tests, recomputed here on the CPU
//! from the read-back G-buffer) against the mean number of lights that actually reach a covered
//! pixel (inside the light's cull radius and, for spots, its outer cone). Their ratio is the work
//! culling leaves that a per-pixel test would not: the lighting pass evaluates every light of its
//! tile's list at every pixel.

use glam::Vec3;
use illume::gpu::interface::light_kind::{DIRECTIONAL as LIGHT_DIRECTIONAL, SPOT as LIGHT_SPOT};
use illume::gpu::interface::material_word;
use illume::gpu::interface::TILE;
use illume::gpu::lights::lights_for_view;
use illume::gpu::GpuLight;
use illume::passes::readback::GBufferReadback;
use illume::scene::Scene;
use rayon::prelude::*;

#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TileStats {
    /// Mean lights per tile list over tiles with geometry, directional lights included, pixel-weighted
    /// (each covered pixel counts its tile's list), i.e. the lights the lighting pass evaluates per pixel.
    pub per_pixel_list: f64,
    /// Mean lights that reach a covered pixel.
    pub per_pixel_reaching: f64,
}

fn v3(a: [f32; 4]) -> Vec3 {
    Vec3::new(a[0], a[1], a[2])
}

/// light_culling.glsl's `local_light_reaches_box` (directional lights always reach).
fn reaches_box(l: &GpuLight, lo: Vec3, hi: Vec3) -> bool {
    if l.kind[0] == LIGHT_DIRECTIONAL {
        return true;
    }
    let (c, r) = (v3(l.position), l.atten[3]);
    if r > 0.0 && (c - c.clamp(lo, hi)).length_squared() > r * r {
        return false;
    }
    if l.kind[0] == LIGHT_SPOT {
        let (center, radius) = (0.5 * (lo + hi), 0.5 * (hi - lo).length());
        let v = center - c;
        let along = v.dot(v3(l.direction));
        let cos_half = l.spot[0];
        let sin_half = (1.0 - cos_half * cos_half).max(0.0).sqrt();
        let closest = cos_half * (v.length_squared() - along * along).max(0.0).sqrt() - along * sin_half;
        return !(closest > radius || (r > 0.0 && along > radius + r) || along < -radius);
    }
    true
}

/// Whether light `l` can light the camera-relative point `p` (range and cone; not N·L).
fn reaches_point(l: &GpuLight, p: Vec3) -> bool {
    if l.kind[0] == LIGHT_DIRECTIONAL {
        return true;
    }
    let to_light = v3(l.position) - p;
    let d = to_light.length();
    let in_range = l.atten[3] <= 0.0 || d < l.atten[3];
    let in_cone = l.kind[0] != LIGHT_SPOT || v3(l.direction).dot(-to_light / d.max(1e-30)) >= l.spot[0];
    in_range && in_cone
}

/// Pixel-light pairs tested for `per_pixel_reaching` at most; beyond it every s-th pixel of every
/// s-th row is tested (a 4096-light 1080p frame would otherwise take minutes on the CPU).
const MAX_POINT_TESTS: f64 = 2e8;

/// The statistics of `gbuffer` (rendered from `eye` at `width` × `height`) for `scene`'s lights.
pub fn measure(scene: &Scene, eye: glam::DVec3, width: u32, height: u32, gbuffer: &GBufferReadback) -> TileStats {
    let lights = lights_for_view(scene, eye);
    let (w, h) = (width as usize, height as usize);
    let t = TILE as usize;
    let covered_pixels = gbuffer.material.iter().filter(|&&m| material_word::is_geometry(m)).count().max(1);
    let stride = ((covered_pixels as f64 * lights.len() as f64 / MAX_POINT_TESTS).sqrt().ceil() as usize).max(1);
    let covered = |x: usize, y: usize| material_word::is_geometry(gbuffer.material[y * w + x]);
    // Per tile row: (Σ list length × covered pixels, covered pixels, Σ reaching lights, sampled pixels).
    let rows: Vec<[u64; 4]> = (0..h.div_ceil(t))
        .into_par_iter()
        .map(|tile_y| {
            let mut sums = [0u64; 4];
            for tx in (0..w).step_by(t) {
                let ys = tile_y * t..(tile_y * t + t).min(h);
                let pixels: Vec<(usize, usize)> =
                    ys.flat_map(|y| (tx..(tx + t).min(w)).map(move |x| (x, y))).filter(|&(x, y)| covered(x, y)).collect();
                if pixels.is_empty() {
                    continue;
                }
                let position = |(x, y): (usize, usize)| Vec3::from(gbuffer.position[y * w + x]);
                let lo = pixels.iter().fold(Vec3::splat(f32::INFINITY), |a, &p| a.min(position(p)));
                let hi = pixels.iter().fold(Vec3::splat(f32::NEG_INFINITY), |a, &p| a.max(position(p)));
                let list = lights.iter().filter(|l| reaches_box(l, lo, hi)).count() as u64;
                sums[0] += list * pixels.len() as u64;
                sums[1] += pixels.len() as u64;
                for &(x, y) in pixels.iter().filter(|&&(x, y)| x % stride == 0 && y % stride == 0) {
                    sums[2] += lights.iter().filter(|l| reaches_point(l, position((x, y)))).count() as u64;
                    sums[3] += 1;
                }
            }
            sums
        })
        .collect();
    let total = rows.iter().fold([0u64; 4], |a, r| [a[0] + r[0], a[1] + r[1], a[2] + r[2], a[3] + r[3]]);
    TileStats {
        per_pixel_list: total[0] as f64 / total[1].max(1) as f64,
        per_pixel_reaching: total[2] as f64 / total[3].max(1) as f64,
    }
}
