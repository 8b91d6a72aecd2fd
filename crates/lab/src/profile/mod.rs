//! Profiling one scene: per-frame samples ([`FrameSample`]: GPU time per pass from the timestamps,
//! the GPU span of the frame, host wall time and its phases), the first frame apart from the rest,
//! warm-up and measured frames ([`FrameCounts`]), and the report `illume profile` prints and saves
//! ([`ProfileReport`]). [`compare`] holds the A/B statistics, [`serve`] the lock-step protocol that
//! compares two builds; `illume profile` (crates/cli) drives them, docs/profiling.md explains them.

pub mod compare;
mod report;
pub mod serve;

pub use report::{OptionsReport, PassRow, PhaseRow, ProfileReport, SceneReport, SetupTimes, IMPLAUSIBLE_FRACTION};

use illume::camera::View;
use illume::options::RenderOptions;
use illume::passes::lighting::LightLoop;
use illume::renderer::Context;
use illume::{FrameTargets, GpuScene, RenderOutput, Result, Scene};
use std::time::{Duration, Instant};

/// The commit this build was made from (`git describe --always --dirty` when it was built;
/// "unknown" outside a git checkout).
pub const BUILD_COMMIT: &str = env!("ILLUME_COMMIT");

/// One pass of one frame.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PassSample {
    pub name: String,
    /// Between its two timestamps.
    pub gpu_ms: f64,
    /// Its first timestamp, after the frame's first.
    pub start_ms: f64,
    pub vertex_invocations: Option<u64>,
    pub fragment_invocations: Option<u64>,
    pub compute_invocations: Option<u64>,
}

impl PassSample {
    /// Shader invocations of every stage; None without pipeline-statistics queries.
    pub fn invocations(&self) -> Option<u64> {
        Some(self.vertex_invocations? + self.fragment_invocations? + self.compute_invocations?)
    }
}

/// One frame: what the GPU's timestamps and the host's clock measured.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FrameSample {
    /// When the frame began, ms after the measurement started (drift shows against it).
    pub at_ms: f64,
    /// Host wall time of the whole frame (`Context::render_into`).
    pub host_ms: f64,
    /// The GPU span: the first pass's first timestamp to the last pass's last.
    pub gpu_ms: f64,
    /// The host's phases ([`illume::renderer::HostPhases`]).
    pub prepare_ms: f64,
    pub record_ms: f64,
    pub submit_wait_ms: f64,
    pub readback_ms: f64,
    pub passes: Vec<PassSample>,
}

impl FrameSample {
    /// The sample of a rendered frame that began `at_ms` into the run and took `host_ms`.
    pub fn new(out: &RenderOutput, at_ms: f64, host_ms: f64) -> Self {
        Self::from_parts(&out.passes, &out.host, at_ms, host_ms)
    }

    /// As [`new`](Self::new), from a frame's passes and host phases (what a caller that drops the
    /// pixels keeps).
    pub fn from_parts(
        passes: &[illume::vulkan::query::PassStats],
        host: &illume::renderer::HostPhases,
        at_ms: f64,
        host_ms: f64,
    ) -> Self {
        let passes: Vec<PassSample> = passes
            .iter()
            .map(|p| PassSample {
                name: p.name.to_string(),
                gpu_ms: p.ms,
                start_ms: p.start_ms,
                vertex_invocations: p.vertex_invocations,
                fragment_invocations: p.fragment_invocations,
                compute_invocations: p.compute_invocations,
            })
            .collect();
        FrameSample {
            at_ms,
            host_ms,
            gpu_ms: passes.iter().map(|p| p.start_ms + p.gpu_ms).fold(0.0, f64::max),
            prepare_ms: host.prepare_ms,
            record_ms: host.record_ms,
            submit_wait_ms: host.submit_wait_ms,
            readback_ms: host.readback_ms,
            passes,
        }
    }

    pub fn pass(&self, name: &str) -> Option<&PassSample> {
        self.passes.iter().find(|p| p.name == name)
    }

    /// GPU time inside the span that no pass's timestamps bracket: the barriers between passes.
    pub fn between_passes_ms(&self) -> f64 {
        self.gpu_ms - self.passes.iter().map(|p| p.gpu_ms).sum::<f64>()
    }
}

/// How many frames are measured.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Measure {
    Frames(u32),
    /// Frames until this much time has passed (at least one frame).
    Duration(Duration),
}

/// The frames of a measurement after the first: warm-up frames (rendered, not reported), then the
/// measured ones.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrameCounts {
    pub warmup: u32,
    pub measure: Measure,
}

impl FrameCounts {
    /// Whether another measured frame is due after `done` of them, `elapsed` after the first.
    pub fn more(&self, done: usize, elapsed: Duration) -> bool {
        match self.measure {
            Measure::Frames(n) => done < n as usize,
            Measure::Duration(d) => done == 0 || elapsed < d,
        }
    }
}

/// What one frame renders: a scene on the device, through a view, with options, into targets.
#[derive(Clone, Copy)]
pub struct FrameSetup<'a> {
    pub scene: &'a Scene,
    pub gpu: &'a GpuScene,
    pub view: &'a View,
    pub options: &'a RenderOptions,
    pub targets: &'a FrameTargets,
}

impl FrameSetup<'_> {
    /// Renders one frame, timed on the host around [`Context::render_into`]; `origin` is the
    /// measurement's start.
    pub fn render(&self, ctx: &Context, origin: Instant) -> Result<(FrameSample, RenderOutput)> {
        let start = Instant::now();
        let out = ctx.render_into(self.scene, self.gpu, self.view, self.options, self.targets)?;
        let host_ms = start.elapsed().as_secs_f64() * 1e3;
        let at_ms = start.saturating_duration_since(origin).as_secs_f64() * 1e3;
        Ok((FrameSample::new(&out, at_ms, host_ms), out))
    }
}

/// The frames of one measurement.
#[derive(Clone, Debug)]
pub struct Frames {
    /// The first frame: its pipelines are created and (on lavapipe) its shaders compiled.
    pub first: FrameSample,
    pub warmup: Vec<FrameSample>,
    pub measured: Vec<FrameSample>,
    /// The renderer's choices (those of the last frame: every frame makes the same).
    pub plan: illume::renderer::FramePlan,
}

/// Renders the first frame, the warm-up frames and the measured frames of `setup`.
pub fn measure(ctx: &Context, setup: &FrameSetup, counts: FrameCounts, origin: Instant) -> Result<Frames> {
    let (first, mut out) = setup.render(ctx, origin)?;
    let mut warmup = Vec::new();
    for _ in 0..counts.warmup {
        let (s, o) = setup.render(ctx, origin)?;
        warmup.push(s);
        out = o;
    }
    let start = Instant::now();
    let mut measured = Vec::new();
    while counts.more(measured.len(), start.elapsed()) {
        let (s, o) = setup.render(ctx, origin)?;
        measured.push(s);
        out = o;
    }
    Ok(Frames { first, warmup, measured, plan: out.plan })
}

/// Which part of a measurement a frame belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FrameKind {
    First,
    Warmup,
    Measured,
}

impl FrameKind {
    pub fn name(self) -> &'static str {
        match self {
            FrameKind::First => "first",
            FrameKind::Warmup => "warmup",
            FrameKind::Measured => "measured",
        }
    }
}

/// One CSV line: a frame of one side.
pub struct CsvFrame<'a> {
    /// "" for a single profile; A or B in a comparison (index then counts pairs).
    pub side: &'a str,
    pub kind: FrameKind,
    pub index: usize,
    pub sample: &'a FrameSample,
}

/// Writes per-frame samples as CSV: side, kind, index, the frame's times, then one column per
/// pass (GPU ms; empty in a frame without the pass).
pub fn write_csv(path: &std::path::Path, frames: &[CsvFrame], policy: &illume::output::Policy<'_>) -> Result<()> {
    let mut passes: Vec<&str> = Vec::new();
    for p in frames.iter().flat_map(|f| &f.sample.passes) {
        if !passes.contains(&p.name.as_str()) {
            passes.push(&p.name);
        }
    }
    let fixed =
        ["side", "kind", "index", "at_ms", "host_ms", "gpu_span_ms", "prepare_ms", "record_ms", "submit_wait_ms", "readback_ms"];
    let header: Vec<String> = fixed.iter().map(|s| s.to_string()).chain(passes.iter().map(|p| format!("{} ms", p))).collect();
    let rows: Vec<Vec<String>> = frames
        .iter()
        .map(|f| {
            let s = f.sample;
            let mut row = vec![f.side.to_string(), f.kind.name().to_string(), f.index.to_string()];
            row.extend(
                [s.at_ms, s.host_ms, s.gpu_ms, s.prepare_ms, s.record_ms, s.submit_wait_ms, s.readback_ms].map(|v| v.to_string()),
            );
            row.extend(passes.iter().map(|p| s.pass(p).map_or(String::new(), |p| p.gpu_ms.to_string())));
            row
        })
        .collect();
    crate::csv_file::write_records(path, &header, &rows, policy)
}

/// The light loop's name (`illume profile`'s `light_loop`).
pub fn light_loop_name(l: LightLoop) -> &'static str {
    match l {
        LightLoop::Unrolled(_) => "unrolled",
        LightLoop::All => "all",
        LightLoop::Tiled => "tiled",
        LightLoop::TiledShared => "tiled-shared",
    }
}

/// The culling a light loop actually does (`illume::options::Culling`'s names).
pub fn culling_used(l: LightLoop) -> &'static str {
    match l {
        LightLoop::Unrolled(_) | LightLoop::All => "off",
        LightLoop::Tiled => "tile-pass",
        LightLoop::TiledShared => "in-pass",
    }
}

/// Where lavapipe's thread count came from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ThreadSource {
    /// The LP_NUM_THREADS environment variable.
    LpNumThreads,
    /// Mesa's default: one thread per CPU this process may run on.
    OnePerCpu,
}

/// lavapipe's rasteriser and compute thread count.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct LavapipeThreads {
    pub count: usize,
    pub source: ThreadSource,
}

impl LavapipeThreads {
    /// LP_NUM_THREADS if it is a number, else one per CPU (Mesa's default).
    pub fn current() -> Self {
        match std::env::var("LP_NUM_THREADS").ok().and_then(|v| v.trim().parse().ok()) {
            Some(count) => LavapipeThreads { count, source: ThreadSource::LpNumThreads },
            None => LavapipeThreads {
                count: std::thread::available_parallelism().map_or(1, |n| n.get()),
                source: ThreadSource::OnePerCpu,
            },
        }
    }
}

impl std::fmt::Display for LavapipeThreads {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.source {
            ThreadSource::LpNumThreads => write!(f, "{} (LP_NUM_THREADS)", self.count),
            ThreadSource::OnePerCpu => write!(f, "{} (one per CPU; LP_NUM_THREADS changes it)", self.count),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frame_counts() {
        let frames = FrameCounts { warmup: 1, measure: Measure::Frames(3) };
        assert!(frames.more(2, Duration::from_secs(100)) && !frames.more(3, Duration::ZERO));
        let timed = FrameCounts { warmup: 0, measure: Measure::Duration(Duration::from_secs(2)) };
        assert!(timed.more(0, Duration::from_secs(5)), "at least one frame");
        assert!(timed.more(4, Duration::from_secs(1)) && !timed.more(4, Duration::from_secs(2)));
    }
}
