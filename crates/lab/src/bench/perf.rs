//! The performance sweep: for each resolution and light count, the deferred renderer with tiled
//! culling (lists from the tile culling pass, and built in the lighting pass's shared memory), the
//! same without culling (brute force), the forward baseline (same equation in a fragment
//! shader, one pass, all lights) and the CPU baseline (same equation over the same G-buffer, f32,
//! rayon + glam); then triangle-count scaling at a fixed light count.

use super::{cpu_baseline, tile_stats};
use crate::profile::{LavapipeThreads, BUILD_COMMIT};
use crate::stats::{median, Summary};
use illume::camera::View;
use illume::gbuffer_layout::GBufferLayout;
use illume::gpu::interface::material_word;
use illume::options::{Culling, RenderOptions, Shading, ShadingMethod};
use illume::renderer::Context;
use illume::scene::builtin::Builtin;
use illume::scene::Scene;
use illume::Result;
use illume::{FrameTargets, GpuScene};

#[derive(Clone, Debug)]
pub struct PerfConfig {
    pub resolutions: Vec<(u32, u32)>,
    pub light_counts: Vec<usize>,
    /// Sphere tessellations (segments) for the triangle-count experiment, at `triangle_lights` lights.
    pub segments: Vec<u32>,
    pub triangle_lights: usize,
    pub spheres_per_side: u32,
    /// Frames per point (median reported); points whose first frame (or CPU run) takes over 2 s run once.
    pub repeats: usize,
    pub cpu_baseline: bool,
    /// Skip brute-force, forward and CPU points above this many pixel-light evaluations (they take
    /// minutes on lavapipe at 4096 lights and 1080p); 0 = no limit.
    pub max_brute_evaluations: f64,
}

impl Default for PerfConfig {
    fn default() -> Self {
        PerfConfig {
            resolutions: vec![(1280, 720), (1920, 1080)],
            light_counts: vec![1, 8, 16, 32, 64, 512, 1024, 4096],
            segments: vec![16, 32, 64, 128, 256],
            triangle_lights: 64,
            spheres_per_side: 4,
            repeats: 3,
            cpu_baseline: true,
            max_brute_evaluations: 0.0,
        }
    }
}

impl PerfConfig {
    /// A small sweep, a smoke check: one small resolution and [`QUICK_FRAMES`] frames per point, so
    /// its numbers are not the README's (the full sweep's).
    pub fn quick() -> Self {
        PerfConfig {
            resolutions: vec![(320, 180)],
            light_counts: vec![1, 8, 64],
            segments: vec![16, 32],
            triangle_lights: 8,
            repeats: QUICK_FRAMES,
            ..Default::default()
        }
    }
}

/// Frames per point of [`PerfConfig::quick`]: a median of 3 at least, not a single frame.
pub const QUICK_FRAMES: usize = 3;

#[derive(Clone, Debug, serde::Serialize)]
pub struct PerfRow {
    pub experiment: &'static str,
    pub variant: &'static str,
    pub width: u32,
    pub height: u32,
    pub lights: usize,
    pub triangles: usize,
    /// G-buffer or raster pass.
    pub geometry_ms: f64,
    /// Lighting: the tile culling and lighting passes (compute), or the CPU loop for the CPU
    /// baseline; 0 for forward (it lights while rasterising: its whole cost is in geometry_ms).
    pub lighting_ms: f64,
    /// The median frame, and the spread of the point's frames (the CPU baseline: of its runs).
    pub frame_ms: f64,
    pub frame_ms_p10: f64,
    pub frame_ms_p90: f64,
    pub frame_ms_min: f64,
    pub frame_ms_max: f64,
    /// Frames measured for the point (fewer than the configured repeats where the first took over 2 s).
    pub frames: usize,
    /// Covered pixels × lights / time of the pass that lights: brute-force-equivalent for the culled
    /// variant (it evaluates fewer).
    pub pixel_lights_per_s: f64,
    /// The frame's tiles: mean light-list length and mean lights reaching a covered pixel (see
    /// [`super::tile_stats`]); the same in every variant's row of a point.
    pub tile_list_lights: f64,
    pub reaching_lights: f64,
    /// Culled rows: the median over frames of (tile culling + lighting ms) ÷ the CPU baseline's ms
    /// in the run that follows the frame. Steadier than the ratio of the two medians: lavapipe's
    /// frames swing between ~1× and ~2× their best (most likely when one of its threads starts
    /// late and the other does both halves of a dispatch), the CPU run next to each frame sees the
    /// same machine.
    pub lighting_vs_cpu: Option<f64>,
    pub device: String,
    /// lavapipe's thread count (empty on other devices).
    pub lavapipe_threads: Option<usize>,
    /// The build (`git describe` when it was built).
    pub commit: &'static str,
}

pub const VARIANTS: [&str; 5] =
    ["deferred, culled", "deferred, brute force", "forward", "CPU baseline", "deferred, culled in-pass"];

/// A variant's frames: medians of geometry ms and lighting ms, and the frame times.
struct FrameMs {
    geometry_ms: f64,
    lighting_ms: f64,
    frame: Summary,
}

struct Bench<'a> {
    ctx: &'a Context,
    config: &'a PerfConfig,
    device: String,
    threads: Option<usize>,
    /// Variants whose pipelines have run once (lavapipe compiles shaders on first use; the light
    /// field's pipelines are the same for every light count, so one warm-up frame per variant does).
    warmed: std::cell::RefCell<Vec<(Culling, Shading)>>,
}

impl Bench<'_> {
    /// Median geometry and lighting ms of the GPU passes over the configured repeats, and the frames' spread.
    fn time(
        &self,
        scene: &Scene,
        gpu: &GpuScene,
        view: &View,
        targets: &FrameTargets,
        options: &RenderOptions,
    ) -> Result<FrameMs> {
        self.time_paired(scene, gpu, view, targets, options, &mut || None).map(|(gpu, _)| gpu)
    }

    /// As [`Self::time`], running `paired` after each frame and returning the median of what it
    /// timed (ms) and the median of the per-frame ratios lighting ms ÷ paired ms too: two
    /// measurements taken in alternation see the same machine (lavapipe and the CPU baseline share
    /// the CPU, whose speed drifts by ±25 % over minutes here).
    fn time_paired(
        &self,
        scene: &Scene,
        gpu: &GpuScene,
        view: &View,
        targets: &FrameTargets,
        options: &RenderOptions,
        paired: &mut dyn FnMut() -> Option<f64>,
    ) -> Result<(FrameMs, Option<(Summary, f64)>)> {
        // One frame outside the measurement: lavapipe compiles a pipeline's shaders on first use.
        let key = (options.culling, options.shading.clone());
        if !self.warmed.borrow().contains(&key) {
            self.ctx.render_into(scene, gpu, view, options, targets)?;
            self.warmed.borrow_mut().push(key);
        }
        let (mut samples, mut paired_samples, mut ratios) = (Vec::new(), Vec::new(), Vec::new());
        for i in 0..self.config.repeats.max(1) {
            let out = self.ctx.render_into(scene, gpu, view, options, targets)?;
            let pass = |names: &[&str]| out.passes.iter().filter(|p| names.contains(&p.name)).map(|p| p.ms).sum::<f64>();
            let sample =
                (pass(&["gbuffer", "raster"]), pass(&["tile culling", "lighting"]), out.passes.iter().map(|p| p.ms).sum::<f64>());
            samples.push(sample);
            let other = paired();
            paired_samples.extend(other);
            ratios.extend(other.map(|ms| sample.1 / ms));
            if i == 0 && (sample.2 > 2000.0 || other.is_some_and(|ms| ms > 2000.0)) {
                break;
            }
        }
        let gpu = FrameMs {
            geometry_ms: median(samples.iter().map(|s| s.0)),
            lighting_ms: median(samples.iter().map(|s| s.1)),
            frame: Summary::of(&samples.iter().map(|s| s.2).collect::<Vec<f64>>()),
        };
        Ok((gpu, (!paired_samples.is_empty()).then(|| (Summary::of(&paired_samples), median(ratios)))))
    }

    fn point(
        &self,
        experiment: &'static str,
        lights: usize,
        segments: u32,
        (w, h): (u32, u32),
        rows: &mut Vec<PerfRow>,
    ) -> Result<()> {
        let built = Builtin::LightField { lights, spheres_per_side: self.config.spheres_per_side, segments }.build()?;
        let view = built.view(w, h);
        let scene = built.scene;
        let gpu = GpuScene::new(self.ctx, &scene)?;
        let layout = GBufferLayout::default();
        let targets = FrameTargets::new(self.ctx, w, h, layout)?;
        let base = RenderOptions { layout, ..Default::default() };
        // Covered pixels (from the G-buffer) for the evaluation rate; also the CPU baseline's input.
        let gbuffer = self
            .ctx
            .render_into(
                &scene,
                &gpu,
                &view,
                &RenderOptions { read_gbuffer: illume::options::GBufferRead::Surfaces, ..base.clone() },
                &targets,
            )?
            .gbuffer
            .expect("requested");
        let covered = gbuffer.material.iter().filter(|&&m| material_word::is_geometry(m)).count() as f64;
        let evaluations = covered * lights as f64;
        let heavy = self.config.max_brute_evaluations > 0.0 && evaluations > self.config.max_brute_evaluations;
        let tiles = tile_stats::measure(&scene, view.eye(), w, h, &gbuffer);
        let mut row = |variant, FrameMs { geometry_ms, lighting_ms, frame }: FrameMs, lighting_vs_cpu| {
            let lit_ms = if lighting_ms > 0.0 { lighting_ms } else { geometry_ms };
            rows.push(PerfRow {
                experiment,
                variant,
                width: w,
                height: h,
                lights,
                triangles: scene.triangle_count(),
                geometry_ms,
                lighting_ms,
                frame_ms: frame.median,
                frame_ms_p10: frame.p10,
                frame_ms_p90: frame.p90,
                frame_ms_min: frame.min,
                frame_ms_max: frame.max,
                frames: frame.n,
                pixel_lights_per_s: evaluations / (lit_ms * 1e-3),
                tile_list_lights: tiles.per_pixel_list,
                reaching_lights: tiles.per_pixel_reaching,
                lighting_vs_cpu,
                device: self.device.clone(),
                lavapipe_threads: self.threads,
                commit: BUILD_COMMIT,
            });
        };
        // The CPU baseline runs in alternation with the culled frames: "the lighting pass is no slower
        // than the CPU baseline" compares the two, and alternation keeps the machine's drift out of it.
        let mut cpu = (self.config.cpu_baseline && !heavy).then(|| cpu_baseline::Timer::new(&scene, &view, &gbuffer));
        let (culled, cpu) = self.time_paired(&scene, &gpu, &view, &targets, &base, &mut || cpu.as_mut().map(|t| t.run_ms()))?;
        row(VARIANTS[0], culled, cpu.map(|(_, ratio)| ratio));
        row(
            VARIANTS[4],
            self.time(&scene, &gpu, &view, &targets, &RenderOptions { culling: Culling::InPass, ..base.clone() })?,
            None,
        );
        if !heavy {
            row(
                VARIANTS[1],
                self.time(&scene, &gpu, &view, &targets, &RenderOptions { culling: Culling::Off, ..base.clone() })?,
                None,
            );
            row(
                VARIANTS[2],
                self.time(
                    &scene,
                    &gpu,
                    &view,
                    &targets,
                    &RenderOptions { shading: Shading::All(ShadingMethod::Forward), ..base.clone() },
                )?,
                None,
            );
            if let Some((ms, _)) = cpu {
                row(VARIANTS[3], FrameMs { geometry_ms: 0.0, lighting_ms: ms.median, frame: ms }, None);
            }
        }
        log::info!("bench: {experiment} {w}×{h}, {lights} lights, {} triangles done", scene.triangle_count());
        Ok(())
    }
}

/// Writes the rows as CSV, one line per row, headers from [`PerfRow`]'s field names.
pub fn write_csv(path: &std::path::Path, rows: &[PerfRow], policy: &illume::output::Policy<'_>) -> Result<()> {
    crate::csv_file::write(path, rows, policy)
}

/// Runs the sweep. `progress` is called after each point with (done, total).
pub fn run(ctx: &Context, config: &PerfConfig, mut progress: impl FnMut(usize, usize)) -> Result<Vec<PerfRow>> {
    let threads = ctx.device.is_lavapipe().then(|| LavapipeThreads::current().count);
    let bench = Bench { ctx, config, device: ctx.device.info.name.clone(), threads, warmed: Default::default() };
    let mut rows = Vec::new();
    let total = config.resolutions.len() * config.light_counts.len() + config.segments.len();
    let mut done = 0;
    for &res in &config.resolutions {
        for &lights in &config.light_counts {
            bench.point("lights", lights, 32, res, &mut rows)?;
            done += 1;
            progress(done, total);
        }
    }
    let res = *config.resolutions.last().unwrap_or(&(1280, 720));
    for &segments in &config.segments {
        bench.point("triangles", config.triangle_lights, segments, res, &mut rows)?;
        done += 1;
        progress(done, total);
    }
    Ok(rows)
}
