//! The CPU baseline: the lighting equation (reference::lighting, instantiated in f32) over the same
//! G-buffer the GPU lighting pass reads, every light for every covered pixel, rows in parallel with
//! rayon. What a straightforward multi-threaded CPU renderer would do with the same data: it reads
//! the G-buffer as stored (view depth, octahedral normals, material words), decodes each pixel in
//! f32 exactly as glsl/lighting.comp does, and writes RGBA f32 texels into an image it keeps between
//! frames, like the GPU's output image.

use glam::Vec3;
use illume::camera::View;
use illume::gbuffer_layout::{decode_normal, decode_position, position_from_depth, GBufferLayout, PositionEncoding};
use illume::gpu::interface::material_word;
use illume::gpu::CameraParams;
use illume::options::SpecularModel;
use illume::passes::readback::GBufferReadback;
use illume::reference::lighting::f32 as eq;
use illume::scene::Scene;
use rayon::prelude::*;
use std::time::Instant;

/// Decodes one pixel's position texel to a camera-relative position, as the lighting pass does.
struct PositionDecoder {
    layout: GBufferLayout,
    camera: CameraParams,
    size: [u32; 2],
}

impl PositionDecoder {
    fn new(layout: GBufferLayout, view: &View) -> Self {
        PositionDecoder { layout, camera: CameraParams::new(view), size: [view.width, view.height] }
    }

    fn decode(&self, texel: &[u8], x: u32, y: u32) -> Vec3 {
        let stored = decode_position(self.layout, texel);
        match self.layout.position {
            PositionEncoding::F32 | PositionEncoding::F16 => Vec3::from(stored),
            PositionEncoding::Depth => Vec3::from(position_from_depth(&self.camera, self.size, x, y, stored[0])),
        }
    }
}

/// Shades the G-buffer once into `out` (RGBA, alpha 1), which has one texel per G-buffer pixel.
pub fn shade_into(scene: &Scene, view: &View, gbuffer: &GBufferReadback, specular: SpecularModel, out: &mut [[f32; 4]]) {
    let eye = view.eye();
    // Camera-relative lights and f32 materials, prepared once (as the GPU path does on the host).
    let lights: Vec<eq::Light> = scene.lights.iter().map(|l| eq::Light::camera_relative(l, eye)).collect();
    let materials: Vec<eq::Material> = scene.materials.iter().map(eq::Material::from).collect();
    let ambient = scene.ambient.as_vec3();
    let background = scene.background.as_vec3().extend(1.0).to_array();
    let encoded = &gbuffer.encoded;
    let (pb, nb) = illume::gbuffer_layout::texel_bytes(encoded.layout);
    let (pb, nb) = (pb as usize, nb as usize);
    let positions = PositionDecoder::new(encoded.layout, view);
    let width = view.width as usize;
    out.par_chunks_mut(width).enumerate().for_each(|(y, row)| {
        for (x, px) in row.iter_mut().enumerate() {
            let i = y * width + x;
            let word = gbuffer.material[i];
            *px = if !material_word::is_geometry(word) {
                background
            } else {
                let m = &materials[material_word::material(word) as usize];
                let p = positions.decode(&encoded.position[i * pb..(i + 1) * pb], x as u32, y as u32);
                let n = if !material_word::has_normal(word) {
                    Vec3::ZERO
                } else {
                    Vec3::from(decode_normal(encoded.layout, &encoded.normal[i * nb..(i + 1) * nb]))
                };
                // Camera-relative position: the eye is the origin.
                eq::shade(&lights, m, ambient, specular, p, n, Vec3::ZERO).extend(1.0).to_array()
            };
        }
    });
}

/// Shades the G-buffer once; returns the linear RGBA image.
pub fn shade(scene: &Scene, view: &View, gbuffer: &GBufferReadback, specular: SpecularModel) -> Vec<[f32; 4]> {
    let mut out = vec![[0.0; 4]; gbuffer.material.len()];
    shade_into(scene, view, gbuffer, specular, &mut out);
    out
}

/// Times the CPU baseline one run at a time, into one image kept between runs. The first run,
/// which also faults the image's pages in, happens in `new` and is not counted, as the GPU's output
/// image is allocated once per size too.
pub struct Timer<'a> {
    scene: &'a Scene,
    view: &'a View,
    gbuffer: &'a GBufferReadback,
    image: Vec<[f32; 4]>,
}

impl<'a> Timer<'a> {
    pub fn new(scene: &'a Scene, view: &'a View, gbuffer: &'a GBufferReadback) -> Self {
        let mut image = vec![[0.0f32; 4]; gbuffer.material.len()];
        shade_into(scene, view, gbuffer, SpecularModel::BlinnPhong, &mut image);
        Timer { scene, view, gbuffer, image }
    }

    /// Wall time in ms of one run.
    pub fn run_ms(&mut self) -> f64 {
        let start = Instant::now();
        shade_into(self.scene, self.view, self.gbuffer, SpecularModel::BlinnPhong, &mut self.image);
        std::hint::black_box(&self.image);
        start.elapsed().as_secs_f64() * 1e3
    }
}
