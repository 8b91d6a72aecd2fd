//! The speed-vs-accuracy chart: every shading method × tessellation × specular model × G-buffer
//! layout on built-in scenes with analytic truth, timed with GPU timestamps and measured against the
//! f64 reference. `illume chart` (crates/cli/src/cli/chart.rs) drives it; this module holds everything but the
//! argument parsing so tests can run a sweep through the library.
//!
//! Per point: one unmeasured warm-up frame (its image is the one compared with the truth — the
//! renderer is deterministic), then `repeats` timed frames; each pass time is the median over the
//! repeats, and the frame time is the median of the per-frame sums of all GPU passes (readback
//! included: it is the same copy for every method at one resolution).

mod pareto;
mod plot;
mod report;

pub use pareto::{cheapest_within, pareto_front, Headline};
pub use plot::{write_png, write_svg};
pub use report::{write_csv, write_summary, Summary};

use crate::stats::median;
use illume::camera::View;
use illume::compare::compare;
use illume::gbuffer_layout::{GBufferLayout, NormalEncoding, PositionEncoding};
use illume::options::{Named, RenderOptions, Shading, ShadingMethod, SpecularModel};
use illume::reference::{render_truth, TruthImage};
use illume::renderer::Context;
use illume::scene::builtin::{BuiltScene, Builtin};
use illume::{FrameTargets, GpuScene};
use std::collections::HashMap;

/// The RMSE the headline asks for: two 8-bit steps.
pub const RMSE_TARGET: f64 = 2.0 / 255.0;

/// The built-in scenes the chart sweeps (src/scene/builtin), each at every tessellation of the sweep.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize)]
pub enum ChartScene {
    GlossySphere,
    SphereOnGround,
}

/// The kebab-case names are used on the command line, in the CSV and in the chart.
impl illume::options::Named for ChartScene {
    const ALL: &'static [Self] = &[ChartScene::GlossySphere, ChartScene::SphereOnGround];
    fn name(self) -> &'static str {
        match self {
            ChartScene::GlossySphere => "glossy-sphere",
            ChartScene::SphereOnGround => "sphere-on-ground",
        }
    }
    fn help(self) -> &'static str {
        match self {
            ChartScene::GlossySphere => "one glossy sphere under a point light",
            ChartScene::SphereOnGround => "a sphere on a ground quad under a spot light",
        }
    }
}

impl ChartScene {
    /// The built-in scene with its spheres at `segments` segments.
    pub fn builtin(self, segments: u32) -> Builtin {
        match self {
            ChartScene::GlossySphere => Builtin::GlossySphere { segments },
            ChartScene::SphereOnGround => Builtin::SphereOnGround { segments },
        }
    }
}

/// What to sweep. Layouts apply to Phong only (the one method that goes through the G-buffer).
#[derive(Clone, Debug)]
pub struct SweepConfig {
    pub scenes: Vec<ChartScene>,
    pub methods: Vec<ShadingMethod>,
    pub segments: Vec<u32>,
    pub speculars: Vec<SpecularModel>,
    pub layouts: Vec<GBufferLayout>,
    pub width: u32,
    pub height: u32,
    /// Timed frames per point (after one warm-up frame).
    pub repeats: u32,
}

impl Default for SweepConfig {
    fn default() -> Self {
        use NormalEncoding as N;
        use PositionEncoding as P;
        let layout = |position, normal| GBufferLayout { position, normal };
        SweepConfig {
            scenes: ChartScene::ALL.to_vec(),
            methods: vec![ShadingMethod::Flat, ShadingMethod::Gouraud, ShadingMethod::Phong],
            segments: vec![8, 16, 32, 64, 128, 256, 512],
            speculars: vec![SpecularModel::BlinnPhong, SpecularModel::Phong],
            // The default (view depth, octahedral normals), the widest (RGBA32F both) and two in
            // between: all three position and all three normal encodings appear.
            layouts: vec![layout(P::Depth, N::Oct16), layout(P::F32, N::F16), layout(P::F32, N::F32), layout(P::F16, N::Oct16)],
            width: 640,
            height: 480,
            repeats: 5,
        }
    }
}

impl SweepConfig {
    /// A small sweep for tests and CI: 3 tessellations, one layout, one specular model, 160×120.
    pub fn quick() -> Self {
        SweepConfig {
            segments: vec![8, 32, 128],
            speculars: vec![SpecularModel::BlinnPhong],
            layouts: vec![GBufferLayout::default()],
            width: 160,
            height: 120,
            repeats: 1,
            ..Default::default()
        }
    }

    /// Number of points the sweep renders.
    pub fn point_count(&self) -> usize {
        let per_method: usize =
            self.methods.iter().map(|&m| if m == ShadingMethod::Phong { self.layouts.len() } else { 1 }).sum();
        self.scenes.len() * self.segments.len() * self.speculars.len() * per_method
    }
}

/// One measured point: a CSV row.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Row {
    pub scene: String,
    pub method: String,
    pub segments: u32,
    pub triangles: usize,
    pub specular: String,
    /// "n/a" for methods that do not use the G-buffer.
    pub position_encoding: String,
    pub normal_encoding: String,
    pub width: u32,
    pub height: u32,
    pub repeats: u32,
    /// Median GPU milliseconds per pass; empty where the method has no such pass.
    pub vertex_lighting_ms: Option<f64>,
    pub triangle_lighting_ms: Option<f64>,
    pub gbuffer_ms: Option<f64>,
    pub lighting_ms: Option<f64>,
    pub raster_ms: Option<f64>,
    pub readback_ms: Option<f64>,
    /// Median over the repeats of the sum of all GPU passes; min and max show the spread.
    pub frame_ms: f64,
    pub frame_ms_min: f64,
    pub frame_ms_max: f64,
    /// Median host wall time of one whole render call (recording, submit, wait, readback copy to
    /// host memory): a cross-check that the GPU timestamps cover the work.
    pub host_frame_ms: f64,
    /// Errors in linear units (1.0 = full scale), largest channel difference per pixel.
    pub rmse: f64,
    pub max_error: f64,
    pub p99: f64,
    pub p999: f64,
    pub within_2_255: f64,
    /// 1 − GPU peak / truth peak: how much of the brightest specular peak is lost.
    pub highlight_loss: f64,
    pub truth_peak: f64,
    pub gpu_peak: f64,
    pub gpu_at_truth_peak: f64,
    pub covered_pixels: usize,
    pub missed_pixels: usize,
    pub device: String,
}

/// The kebab-case name of a value (the CSV and the command line use the same words).
pub fn value_name<T: illume::options::Named>(v: T) -> String {
    v.name().to_string()
}

/// One point to measure: a scene at one tessellation, uploaded, and the options to render it with.
struct Point<'a> {
    chart_scene: ChartScene,
    segments: u32,
    built: &'a BuiltScene,
    gpu: &'a GpuScene,
    view: &'a View,
    method: ShadingMethod,
    options: RenderOptions,
    /// None for methods that do not use the G-buffer (the CSV says "n/a").
    layout: Option<GBufferLayout>,
}

/// Renders one warm-up frame (compared with the truth) and `repeats` timed frames.
fn measure(ctx: &Context, p: &Point, target: &FrameTargets, truth: &TruthImage, repeats: u32) -> illume::Result<Row> {
    let first = ctx.render_into(&p.built.scene, p.gpu, p.view, &p.options, target)?;
    let stats = compare(&first.pixels, truth, p.built.scene.background);
    let mut passes: HashMap<&'static str, Vec<f64>> = HashMap::new();
    let (mut frames, mut host) = (Vec::new(), Vec::new());
    for _ in 0..repeats {
        let t = std::time::Instant::now();
        let out = ctx.render_into(&p.built.scene, p.gpu, p.view, &p.options, target)?;
        host.push(t.elapsed().as_secs_f64() * 1e3);
        for &illume::vulkan::query::PassStats { name, ms, .. } in &out.passes {
            passes.entry(name).or_default().push(ms);
        }
        frames.push(out.passes.iter().map(|p| p.ms).sum::<f64>());
    }
    let pass = |name: &str| passes.get(name).map(|v| median(v.iter().copied()));
    let encoding = |f: fn(GBufferLayout) -> String| p.layout.map(f).unwrap_or_else(|| "n/a".into());
    Ok(Row {
        scene: p.chart_scene.name().into(),
        method: value_name(p.method),
        segments: p.segments,
        triangles: p.built.scene.triangle_count(),
        specular: value_name(p.options.specular),
        position_encoding: encoding(|l| value_name(l.position)),
        normal_encoding: encoding(|l| value_name(l.normal)),
        width: p.view.width,
        height: p.view.height,
        repeats,
        vertex_lighting_ms: pass("vertex lighting"),
        triangle_lighting_ms: pass("triangle lighting"),
        gbuffer_ms: pass("gbuffer"),
        lighting_ms: pass("lighting"),
        raster_ms: pass("raster"),
        readback_ms: pass("readback"),
        frame_ms: median(frames.iter().copied()),
        frame_ms_min: frames.iter().copied().fold(f64::INFINITY, f64::min),
        frame_ms_max: frames.iter().copied().fold(0.0, f64::max),
        host_frame_ms: median(host),
        rmse: stats.rmse,
        max_error: stats.max,
        p99: stats.p99,
        p999: stats.p999,
        within_2_255: stats.within_2_255,
        highlight_loss: stats.highlight_loss(),
        truth_peak: stats.truth_peak,
        gpu_peak: stats.gpu_peak,
        gpu_at_truth_peak: stats.gpu_at_truth_peak,
        covered_pixels: stats.covered,
        missed_pixels: stats.missed,
        device: ctx.device.info.name.clone(),
    })
}

/// Runs the sweep. `progress` sees each row as it is measured (the CLI prints it).
pub fn run_sweep(ctx: &Context, config: &SweepConfig, progress: &mut dyn FnMut(&Row)) -> illume::Result<Vec<Row>> {
    let (width, height) = (config.width, config.height);
    let repeats = config.repeats.max(1);
    // Targets depend on size and layout only: made once per layout, reused by every point.
    let mut targets: HashMap<GBufferLayout, FrameTargets> = HashMap::new();
    let mut rows = Vec::with_capacity(config.point_count());
    for &chart_scene in &config.scenes {
        // The truth depends on the scene and the specular model only, not on the mesh.
        let mut truths: HashMap<SpecularModel, TruthImage> = HashMap::new();
        for &segments in &config.segments {
            let built = chart_scene.builtin(segments).build()?;
            let gpu = GpuScene::new(ctx, &built.scene)?;
            let view = View::new(&built.camera, width, height);
            for &specular in &config.speculars {
                let truth =
                    truths.entry(specular).or_insert_with(|| render_truth(&built.scene, &built.surfaces, &view, specular));
                for &shading in &config.methods {
                    let layouts: Vec<Option<GBufferLayout>> = if shading == ShadingMethod::Phong {
                        config.layouts.iter().copied().map(Some).collect()
                    } else {
                        vec![None]
                    };
                    for layout in layouts {
                        let options = RenderOptions {
                            specular,
                            shading: Shading::All(shading),
                            layout: layout.unwrap_or_default(),
                            ..Default::default()
                        };
                        let target = match targets.entry(options.layout) {
                            std::collections::hash_map::Entry::Occupied(e) => e.into_mut(),
                            std::collections::hash_map::Entry::Vacant(e) => {
                                e.insert(FrameTargets::new(ctx, width, height, options.layout)?)
                            }
                        };
                        let point = Point {
                            chart_scene,
                            segments,
                            built: &built,
                            gpu: &gpu,
                            view: &view,
                            method: shading,
                            options,
                            layout,
                        };
                        let row = measure(ctx, &point, target, truth, repeats)?;
                        progress(&row);
                        rows.push(row);
                    }
                }
            }
        }
    }
    Ok(rows)
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn point_count_applies_layouts_to_phong_only() {
        let c = SweepConfig::default();
        // 2 scenes × 7 tessellations × 2 specular × (flat + Gouraud + 4 Phong layouts).
        assert_eq!(c.point_count(), 2 * 7 * 2 * 6);
    }
}
