//! `illume profile`: per-pass GPU time, host time and shader invocations of one scene, frame by
//! frame, with the first frame apart; `--threads` repeats it at several lavapipe thread counts;
//! `--compare`, `--compare-binary` and `--compare-json` compare two option sets, two builds or
//! two saved runs. docs/profiling.md says what each number is and how it is computed.

mod ab;
mod argv;
mod table;
mod threads;

use super::{DeviceArgs, ForceArg, SceneArgs, ShadingArg};
use anyhow::Context as _;
use illume::camera::View;
use illume::options::Named;
use illume::output::Policy;
use illume::{FrameTargets, GpuScene, RenderOptions, Scene};
use illume_lab::profile::{
    self, CsvFrame, FrameCounts, FrameKind, FrameSetup, Frames, LavapipeThreads, Measure, OptionsReport, ProfileReport,
    SceneReport, SetupTimes,
};
use illume_lab::trace::{FrameTracks, HostPhase, Trace};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    scene: SceneArgs,
    /// Frames rendered after the first and before the measured ones, not in the statistics
    #[arg(long, default_value_t = 2)]
    warmup: u32,
    /// Measured frames (with --compare: pairs, one frame of each side) [default: 20]
    #[arg(long, visible_aliases = ["repeat", "repeats"], conflicts_with = "duration")]
    frames: Option<u32>,
    /// Measure for this many seconds instead of a number of frames (at least one frame)
    #[arg(long, value_name = "SECONDS")]
    duration: Option<f64>,
    /// Write the report as JSON to FILE, or to standard output with `-` (the table then goes to
    /// standard error)
    #[arg(long, value_name = "FILE")]
    json: Option<PathBuf>,
    /// Write every frame's samples as CSV
    #[arg(long, value_name = "FILE")]
    csv: Option<PathBuf>,
    /// Write a Chrome trace-event JSON (Perfetto, chrome://tracing): host phases and GPU passes
    #[arg(long, value_name = "FILE")]
    trace: Option<PathBuf>,
    /// Profile at each of these lavapipe thread counts, each in its own process (LP_NUM_THREADS)
    #[arg(long, value_delimiter = ',', value_name = "N,N,…")]
    threads: Option<Vec<usize>>,
    /// Paired A/B of two option sets, each read as this command's scene flags on top of those
    /// given: frames alternate between A and B
    #[arg(long, num_args = 2, value_names = ["A", "B"], allow_hyphen_values = true)]
    compare: Option<Vec<String>>,
    /// Paired A/B of this build (A) against another illume build (B), in lock-step processes
    #[arg(long, value_name = "OTHER_ILLUME")]
    compare_binary: Option<PathBuf>,
    /// Unpaired comparison of two reports saved with --json
    #[arg(long, num_args = 2, value_names = ["A_JSON", "B_JSON"])]
    compare_json: Option<Vec<PathBuf>>,
    #[command(flatten)]
    force: ForceArg,
    /// Serve frames on stdin/stdout for --compare-binary (lab::profile::serve's protocol)
    #[arg(long, hide = true)]
    serve: bool,
    #[command(flatten)]
    device: DeviceArgs,
}

/// Measured frames when neither --frames nor --duration is given.
const DEFAULT_FRAMES: u32 = 20;

/// What the command does.
enum Mode {
    Single,
    Threads(Vec<usize>),
    Compare(String, String),
    CompareBinary(PathBuf),
    CompareJson(PathBuf, PathBuf),
    Serve,
}

impl Args {
    fn mode(&self) -> anyhow::Result<Mode> {
        let given = [
            ("--threads", self.threads.is_some()),
            ("--compare", self.compare.is_some()),
            ("--compare-binary", self.compare_binary.is_some()),
            ("--compare-json", self.compare_json.is_some()),
            ("--serve", self.serve),
        ];
        let named: Vec<&str> = given.iter().filter(|(_, on)| *on).map(|(n, _)| *n).collect();
        anyhow::ensure!(named.len() <= 1, "{} cannot be combined: run them one at a time", named.join(" and "));
        Ok(if let Some(t) = &self.threads {
            anyhow::ensure!(!t.is_empty() && t.iter().all(|&n| (1..=1024).contains(&n)), "--threads: each count from 1 to 1024");
            anyhow::ensure!(
                self.csv.is_none() && self.trace.is_none(),
                "--threads writes one table (and --json); profile one thread count at a time for --csv or --trace"
            );
            Mode::Threads(t.clone())
        } else if let Some(c) = &self.compare {
            Mode::Compare(c[0].clone(), c[1].clone())
        } else if let Some(b) = &self.compare_binary {
            Mode::CompareBinary(b.clone())
        } else if let Some(j) = &self.compare_json {
            anyhow::ensure!(
                self.csv.is_none() && self.trace.is_none(),
                "--compare-json reads saved reports: it writes no --csv or --trace"
            );
            Mode::CompareJson(j[0].clone(), j[1].clone())
        } else if self.serve {
            Mode::Serve
        } else {
            Mode::Single
        })
    }

    fn counts(&self) -> anyhow::Result<FrameCounts> {
        anyhow::ensure!(self.warmup <= 10_000, "--warmup {} is out of range (0 to 10000)", self.warmup);
        let measure = match (self.frames, self.duration) {
            (Some(n), _) => {
                anyhow::ensure!((1..=100_000).contains(&n), "--frames {n} is out of range (1 to 100000)");
                Measure::Frames(n)
            }
            (None, Some(s)) => {
                anyhow::ensure!(
                    s.is_finite() && s > 0.0 && s <= 86_400.0,
                    "--duration {s} must be a number of seconds from 0 to 86400"
                );
                Measure::Duration(Duration::from_secs_f64(s))
            }
            (None, None) => Measure::Frames(DEFAULT_FRAMES),
        };
        Ok(FrameCounts { warmup: self.warmup, measure })
    }

    /// The files this run writes (`-` left out: standard output).
    fn outputs(&self) -> impl Iterator<Item = &Path> {
        [&self.json, &self.csv, &self.trace].into_iter().flatten().map(PathBuf::as_path).filter(|p| p.as_os_str() != "-")
    }

    /// Calls `f` with the write policy of the output `path`: never the scene or a report this run
    /// reads, never another of its outputs, links and other users' files only with `--force`.
    fn with_policy<T>(&self, path: &Path, f: impl FnOnce(&Policy<'_>) -> T) -> T {
        let scene = self.scene.path();
        let mut inputs = vec![scene.as_path()];
        inputs.extend(self.compare_json.iter().flatten().map(PathBuf::as_path));
        inputs.extend(self.compare_binary.as_deref());
        let others: Vec<&Path> = self.outputs().filter(|p| *p != path).collect();
        f(&Policy { replace: self.force.replace(), inputs: &inputs, outputs: &others })
    }

    /// Fails before anything is read or measured if an output could not be written.
    fn check_outputs(&self) -> anyhow::Result<()> {
        for path in [&self.json, &self.csv, &self.trace].into_iter().flatten() {
            if path.as_os_str() == "-" {
                anyhow::ensure!(Some(path) == self.json.as_ref(), "only --json writes to standard output (`-`)");
            }
        }
        let mut seen: Vec<&Path> = Vec::new();
        for path in self.outputs() {
            anyhow::ensure!(!seen.contains(&path), "{}: named for two outputs; give each its own file", path.display());
            seen.push(path);
            self.with_policy(path, |policy| illume::output::check_path(path, policy))?;
        }
        Ok(())
    }
}

/// Where the table goes: standard error when the JSON takes standard output.
fn table_to_stderr(a: &Args) -> bool {
    a.json.as_deref() == Some(Path::new("-"))
}

/// Writes `value` as the `--json` output.
fn write_json(a: &Args, path: &Path, value: &impl serde::Serialize) -> anyhow::Result<()> {
    if path.as_os_str() == "-" {
        println!("{}", serde_json::to_string_pretty(value).context("serialising the report")?);
        Ok(())
    } else {
        Ok(a.with_policy(path, |policy| illume_lab::out_file::write_json(path, value, policy))?)
    }
}

pub fn run(a: Args) -> anyhow::Result<()> {
    let mode = a.mode()?;
    let counts = a.counts()?;
    a.check_outputs()?;
    match mode {
        Mode::Single => single(&a, counts),
        Mode::Threads(t) => threads::run(&a, &t),
        Mode::Compare(x, y) => ab::in_process(&a, counts, &x, &y),
        Mode::CompareBinary(other) => ab::two_builds(&a, counts, &other),
        Mode::CompareJson(x, y) => ab::saved(&a, &x, &y),
        Mode::Serve => ab::serve(&a, counts),
    }
}

/// `--shading` as its name.
fn shading_name(s: ShadingArg) -> &'static str {
    match s {
        ShadingArg::All(m) => m.name(),
        ShadingArg::Auto => "auto",
    }
}

/// A scene loaded and uploaded, with the view, options and targets of one side.
struct Loaded {
    scene: Scene,
    view: View,
    options: RenderOptions,
    gpu: GpuScene,
    targets: FrameTargets,
    setup: SetupTimes,
}

impl Loaded {
    fn setup(&self) -> FrameSetup<'_> {
        FrameSetup { scene: &self.scene, gpu: &self.gpu, view: &self.view, options: &self.options, targets: &self.targets }
    }

    fn scene_report(&self, args: &SceneArgs) -> SceneReport {
        SceneReport {
            scene: args.scene.as_ref().map_or("default scene".into(), |p| p.display().to_string()),
            width: self.view.width,
            height: self.view.height,
            triangles: self.scene.triangle_count(),
            lights: self.scene.lights.len(),
        }
    }
}

/// The host's set-up, timed (and traced on `host`): load, context, upload, targets.
fn load(
    args: &SceneArgs,
    device: &DeviceArgs,
    trace: Option<(&mut Trace, FrameTracks)>,
) -> anyhow::Result<(illume::Context, Loaded)> {
    let options = args.options()?;
    let t0 = Instant::now();
    let (scene, view) = args.load()?;
    let t1 = Instant::now();
    let ctx = device.context()?;
    let t2 = Instant::now();
    let gpu = GpuScene::new(&ctx, &scene)?;
    let t3 = Instant::now();
    let targets = FrameTargets::new(&ctx, view.width, view.height, options.layout)?;
    let t4 = Instant::now();
    let ms = |a: Instant, b: Instant| (b - a).as_secs_f64() * 1e3;
    if let Some((t, tracks)) = trace {
        for (phase, from, to) in
            [(HostPhase::Load, t0, t1), (HostPhase::Context, t1, t2), (HostPhase::Upload, t2, t3), (HostPhase::Targets, t3, t4)]
        {
            t.host_phase(tracks.host, phase, from, to);
        }
    }
    let setup = SetupTimes { load_ms: ms(t0, t1), context_ms: ms(t1, t2), upload_ms: ms(t2, t3), targets_ms: ms(t3, t4) };
    Ok((ctx, Loaded { scene, view, options, gpu, targets, setup }))
}

/// lavapipe's thread count on a lavapipe device.
fn threads_of(ctx: &illume::Context) -> Option<LavapipeThreads> {
    ctx.device.is_lavapipe().then(LavapipeThreads::current)
}

/// Adds a side's frames to a trace: the first, the warm-up and the measured, each at its start.
fn trace_frames(trace: &mut Trace, tracks: FrameTracks, origin_us: f64, frames: &Frames) {
    let all = std::iter::once((FrameKind::First, 0, &frames.first))
        .chain(frames.warmup.iter().enumerate().map(|(i, s)| (FrameKind::Warmup, i, s)))
        .chain(frames.measured.iter().enumerate().map(|(i, s)| (FrameKind::Measured, i, s)));
    for (kind, i, s) in all {
        let name = match kind {
            FrameKind::First => "first frame (pipelines + JIT)".to_string(),
            _ => format!("{} frame {i}", kind.name()),
        };
        trace.frame(tracks, &name, origin_us + s.at_ms * 1e3, s);
    }
}

/// The CSV lines of one side's frames.
fn csv_frames<'a>(side: &'a str, frames: &'a Frames) -> Vec<CsvFrame<'a>> {
    std::iter::once(CsvFrame { side, kind: FrameKind::First, index: 0, sample: &frames.first })
        .chain(frames.warmup.iter().enumerate().map(|(index, sample)| CsvFrame { side, kind: FrameKind::Warmup, index, sample }))
        .chain(frames.measured.iter().enumerate().map(|(index, sample)| CsvFrame {
            side,
            kind: FrameKind::Measured,
            index,
            sample,
        }))
        .collect()
}

fn single(a: &Args, counts: FrameCounts) -> anyhow::Result<()> {
    let origin = Instant::now();
    let mut trace = a.trace.as_ref().map(|_| {
        let mut t = Trace::starting_at(origin);
        t.name_process("illume profile");
        let tracks = t.frame_tracks("");
        (t, tracks)
    });
    let (ctx, loaded) = load(&a.scene, &a.device, trace.as_mut().map(|(t, tracks)| (t, *tracks)))?;
    let frames_origin = Instant::now();
    let frames = profile::measure(&ctx, &loaded.setup(), counts, frames_origin)?;
    let report = ProfileReport::new(
        &ctx.device.info.name,
        threads_of(&ctx),
        loaded.scene_report(&a.scene),
        OptionsReport::new(shading_name(a.scene.render.shading), &loaded.options, &frames.plan),
        loaded.setup,
        frames.clone(),
    );
    let table = table::report(&report);
    if table_to_stderr(a) {
        eprint!("{table}");
    } else {
        print!("{table}");
    }
    if let Some(path) = &a.json {
        write_json(a, path, &report)?;
    }
    if let Some(path) = &a.csv {
        a.with_policy(path, |policy| profile::write_csv(path, &csv_frames("", &frames), policy))?;
    }
    if let (Some(path), Some((mut t, tracks))) = (&a.trace, trace) {
        let origin_us = t.us(frames_origin);
        trace_frames(&mut t, tracks, origin_us, &frames);
        a.with_policy(path, |policy| t.write(path, policy))?;
    }
    super::check_validation(&ctx)?;
    Ok(())
}
