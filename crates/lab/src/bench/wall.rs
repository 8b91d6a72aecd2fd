//! `illume bench wall`: brute-force lighting throughput. A wall that fills the view, lit by point
//! lights without a range, rendered with culling off, so that the lighting pass evaluates every
//! light at every pixel; the rate is covered pixels × lights ÷ the lighting pass's time. This is
//! the per-light cost of the lighting equation as lavapipe runs it, with no culling to hide it.

use crate::stats::median;
use glam::DVec3;
use illume::camera::{look_at, View};
use illume::gpu::interface::material_word;
use illume::options::{Culling, RenderOptions, Specialization};
use illume::renderer::Context;
use illume::scene::builtin::{hash01, point_light};
use illume::scene::{Attenuation, Material, Scene, SceneBuilder};
use illume::{FrameTargets, GpuScene, Result};

/// The camera's distance from the wall and its vertical field of view: at 16:9 the view sees
/// about ±4.3 × ±2.4 of the wall, which reaches ±10.
const EYE_DISTANCE: f64 = 4.0;
const YFOV: f64 = 0.9;
const WALL_HALF_SIDE: f64 = 10.0;

#[derive(Clone, Debug)]
pub struct WallConfig {
    pub width: u32,
    pub height: u32,
    pub lights: usize,
    /// Measured frames (after one that compiles the pipelines).
    pub frames: usize,
    /// Also render every frame with the light loop not unrolled, alternating frame by frame.
    pub compare_loop: bool,
}

impl Default for WallConfig {
    fn default() -> Self {
        WallConfig { width: 1920, height: 1080, lights: 64, frames: 5, compare_loop: false }
    }
}

#[derive(Clone, Debug, serde::Serialize)]
pub struct WallResult {
    pub width: u32,
    pub height: u32,
    pub lights: usize,
    /// Pixels with geometry (the whole image when the wall fills the view).
    pub covered_pixels: usize,
    /// The lighting pass's GPU time of each measured frame.
    pub lighting_ms: Vec<f64>,
    pub median_lighting_ms: f64,
    /// covered pixels × lights ÷ the median lighting time.
    pub pixel_lights_per_s: f64,
    /// With `compare_loop`: the same for the loop that is not unrolled, its frames alternating
    /// with the others in one process.
    pub loop_side: Option<LoopSide>,
    pub device: String,
}

/// The not-unrolled side of a paired run.
#[derive(Clone, Debug, serde::Serialize)]
pub struct LoopSide {
    pub lighting_ms: Vec<f64>,
    pub median_lighting_ms: f64,
    pub pixel_lights_per_s: f64,
    /// Median over the pairs of (default frame ÷ the loop's frame rendered next to it).
    pub median_ratio: f64,
    /// Pairs in which the default frame was faster.
    pub default_faster: usize,
}

/// The wall (facing the camera, +Z) under `lights` point lights with KHR 1/d² attenuation and no
/// range, spread over the visible part of the wall between 0.5 and 2.5 in front of it; a glossy
/// material, so that the specular term is evaluated too. Returns the scene and its view.
pub fn scene(lights: usize, width: u32, height: u32) -> Result<(Scene, View)> {
    let mut b = SceneBuilder::new().ambient(DVec3::splat(0.02)).background(DVec3::new(0.01, 0.01, 0.02));
    let material = b.material(Material {
        name: Some("wall".into()),
        ka: DVec3::splat(0.3),
        kd: DVec3::new(0.6, 0.55, 0.5),
        ks: DVec3::splat(0.3),
        shininess: 60.0,
        two_sided: false,
        emissive: DVec3::ZERO,
        inputs: Default::default(),
    });
    let side = 2.0 * WALL_HALF_SIDE;
    b.quad(DVec3::new(-WALL_HALF_SIDE, -WALL_HALF_SIDE, 0.0), DVec3::new(side, 0.0, 0.0), DVec3::new(0.0, side, 0.0), material);
    for i in 0..lights {
        let position = DVec3::new(4.5 * (2.0 * hash01(i, 1) - 1.0), 2.5 * (2.0 * hash01(i, 2) - 1.0), 0.5 + 2.0 * hash01(i, 3));
        // About 0.5 in all where the lights crowd, whatever their number.
        let intensity = 2.0 / lights.max(1) as f64;
        b.light(point_light(position, intensity, Attenuation::Khr { range: None }));
    }
    let camera = look_at(DVec3::new(0.0, 0.0, EYE_DISTANCE), DVec3::ZERO, DVec3::Y, YFOV, 0.1);
    let view = View::new(&camera, width, height);
    b.camera(camera);
    Ok((b.build()?, view))
}

/// Renders the wall `config.frames` times (after a warm-up frame) with culling off and reports the
/// lighting pass's time and evaluation rate.
pub fn run(ctx: &Context, config: &WallConfig) -> Result<WallResult> {
    let (scene, view) = scene(config.lights, config.width, config.height)?;
    let gpu = GpuScene::new(ctx, &scene)?;
    let options = RenderOptions { culling: Culling::Off, ..Default::default() };
    let targets = FrameTargets::new(ctx, config.width, config.height, options.layout)?;
    // The warm-up frame (lavapipe compiles pipelines on first use) also counts the covered pixels.
    let first = ctx.render_into(
        &scene,
        &gpu,
        &view,
        &RenderOptions { read_gbuffer: illume::options::GBufferRead::Surfaces, ..options.clone() },
        &targets,
    )?;
    let gbuffer = first.gbuffer.expect("requested");
    let covered_pixels = gbuffer.material.iter().filter(|&&m| material_word::is_geometry(m)).count();
    let looped =
        RenderOptions { specialization: Specialization { unrolled_lights: false, ..options.specialization }, ..options.clone() };
    let lighting = |options: &RenderOptions| -> Result<f64> {
        let out = ctx.render_into(&scene, &gpu, &view, options, &targets)?;
        Ok(out.passes.iter().filter(|p| p.name == "lighting").map(|p| p.ms).sum::<f64>())
    };
    if config.compare_loop {
        lighting(&looped)?;
    }
    let (mut lighting_ms, mut loop_ms) = (Vec::new(), Vec::new());
    for _ in 0..config.frames.max(1) {
        lighting_ms.push(lighting(&options)?);
        if config.compare_loop {
            loop_ms.push(lighting(&looped)?);
        }
    }
    let median_lighting_ms = median(lighting_ms.iter().copied());
    let rate = |ms: f64| covered_pixels as f64 * config.lights as f64 / (ms * 1e-3);
    let loop_side = config.compare_loop.then(|| {
        let median_loop_ms = median(loop_ms.iter().copied());
        LoopSide {
            median_ratio: median(lighting_ms.iter().zip(&loop_ms).map(|(a, b)| a / b)),
            default_faster: lighting_ms.iter().zip(&loop_ms).filter(|(a, b)| a < b).count(),
            pixel_lights_per_s: rate(median_loop_ms),
            median_lighting_ms: median_loop_ms,
            lighting_ms: loop_ms,
        }
    });
    Ok(WallResult {
        width: config.width,
        height: config.height,
        lights: config.lights,
        covered_pixels,
        pixel_lights_per_s: rate(median_lighting_ms),
        median_lighting_ms,
        lighting_ms,
        loop_side,
        device: ctx.device.info.name.clone(),
    })
}
