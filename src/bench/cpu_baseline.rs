//! The CPU baseline: the lighting equation (reference::lighting, instantiated in f32) over the same
//! G-buffer the GPU lighting pass reads, every light for every covered pixel, rows in parallel with
//! rayon. What a straightforward multi-threaded CPU renderer would do with the same data.

use crate::camera::View;
use crate::options::SpecularModel;
use crate::reference::lighting::f32 as eq;
use crate::renderer::GBufferReadback;
use crate::scene::Scene;
use glam::Vec3;
use rayon::prelude::*;
use std::time::Instant;

/// Shades the G-buffer once; returns the linear image.
pub fn shade(scene: &Scene, view: &View, gbuffer: &GBufferReadback, specular: SpecularModel) -> Vec<Vec3> {
    let eye = view.eye();
    // Camera-relative lights and f32 materials, prepared once (as the GPU path does on the host).
    let lights: Vec<eq::Light> = scene.lights.iter().map(|l| eq::Light::camera_relative(l, eye)).collect();
    let materials: Vec<eq::Material> = scene.materials.iter().map(eq::Material::from).collect();
    let ambient = scene.ambient.as_vec3();
    let background = scene.background.as_vec3();
    let width = view.width as usize;
    let mut out = vec![Vec3::ZERO; gbuffer.material.len()];
    out.par_chunks_mut(width).enumerate().for_each(|(y, row)| {
        for (x, px) in row.iter_mut().enumerate() {
            let i = y * width + x;
            let word = gbuffer.material[i];
            *px = if word == u32::MAX {
                background
            } else {
                let m = &materials[(word & 0x7FFF_FFFF) as usize];
                let n = if word & 0x8000_0000 != 0 { Vec3::ZERO } else { Vec3::from(gbuffer.normal[i]) };
                // Camera-relative position: the eye is the origin.
                eq::shade(&lights, m, ambient, specular, Vec3::from(gbuffer.position[i]), n, Vec3::ZERO)
            };
        }
    });
    out
}

/// Median wall time in ms of shading the G-buffer `repeats` times (one run when a run exceeds 2 s).
pub fn time_ms(scene: &Scene, view: &View, gbuffer: &GBufferReadback, repeats: usize) -> f64 {
    let mut samples = Vec::new();
    for _ in 0..repeats.max(1) {
        let start = Instant::now();
        let image = shade(scene, view, gbuffer, SpecularModel::BlinnPhong);
        std::hint::black_box(&image);
        samples.push(start.elapsed().as_secs_f64() * 1e3);
        if samples[0] > 2000.0 {
            break;
        }
    }
    samples.sort_by(f64::total_cmp);
    samples[samples.len() / 2]
}
