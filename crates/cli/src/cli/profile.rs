//! `illume profile`: per-pass GPU time and shader invocations of one scene, repeated.

use super::{lighting_args, DeviceArgs, LightingArgs, SceneArgs};
use anyhow::Context as _;
use illume::options::Named;
use illume::FrameTargets;
use illume::GpuScene;
use illume_lab::stats::median;
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    scene: SceneArgs,
    #[command(flatten)]
    lighting: LightingArgs,
    /// Frames to render; the table reports the median, min and max of each pass
    #[arg(long, default_value_t = 5)]
    repeat: u32,
    /// Write the measurements as JSON here
    #[arg(long)]
    json: Option<PathBuf>,
    #[command(flatten)]
    device: DeviceArgs,
}

#[derive(serde::Serialize)]
struct PassRow {
    pass: String,
    median_ms: f64,
    min_ms: f64,
    max_ms: f64,
    share: f64,
    vertex_invocations: Option<u64>,
    fragment_invocations: Option<u64>,
    compute_invocations: Option<u64>,
}

#[derive(serde::Serialize)]
struct Report {
    device: String,
    lavapipe_threads: Option<String>,
    scene: String,
    width: u32,
    height: u32,
    triangles: usize,
    lights: usize,
    options: String,
    frames: u32,
    frame_median_ms: f64,
    passes: Vec<PassRow>,
}

/// lavapipe's rasteriser/compute thread count: LP_NUM_THREADS, else one per CPU (Mesa's default).
pub fn lavapipe_threads() -> String {
    match std::env::var("LP_NUM_THREADS") {
        Ok(v) => format!("{v} (LP_NUM_THREADS)"),
        Err(_) => format!(
            "{} (default: one per CPU; set LP_NUM_THREADS to change)",
            std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1)
        ),
    }
}

pub fn run(a: Args) -> anyhow::Result<()> {
    anyhow::ensure!(a.repeat >= 1 && a.repeat <= 10_000, "--repeat {} is out of range (1 to 10000)", a.repeat);
    let options = a.scene.options()?;
    let overrides = a.lighting.overrides()?;
    let (scene, view) = a.scene.load()?;
    let (scene, view) = lighting_args::apply(&overrides, scene, view)?;
    let ctx = a.device.context()?;
    let gpu = GpuScene::new(&ctx, &scene)?;
    let targets = FrameTargets::new(&ctx, view.width, view.height, options.layout)?;
    // One frame outside the measurement: the first use of a pipeline may pay one-off costs.
    ctx.render_into(&scene, &gpu, &view, &options, &targets)?;
    let mut frames = Vec::new();
    for _ in 0..a.repeat {
        frames.push(ctx.render_into(&scene, &gpu, &view, &options, &targets)?.passes);
    }
    let frame_median = median(frames.iter().map(|f| f.iter().map(|p| p.ms).sum()));
    let passes = frames[0]
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let ms: Vec<f64> = frames.iter().map(|f| f[i].ms).collect();
            let med = median(ms.iter().copied());
            PassRow {
                pass: p.name.to_string(),
                median_ms: med,
                min_ms: ms.iter().copied().fold(f64::INFINITY, f64::min),
                max_ms: ms.iter().copied().fold(f64::NEG_INFINITY, f64::max),
                share: if frame_median > 0.0 { med / frame_median } else { 0.0 },
                vertex_invocations: p.vertex_invocations,
                fragment_invocations: p.fragment_invocations,
                compute_invocations: p.compute_invocations,
            }
        })
        .collect();
    let report = Report {
        device: ctx.device.info.name.clone(),
        lavapipe_threads: ctx.device.is_lavapipe().then(lavapipe_threads),
        scene: a.scene.scene.as_ref().map_or("default scene".into(), |p| p.display().to_string()),
        width: view.width,
        height: view.height,
        triangles: scene.triangle_count(),
        lights: scene.lights.len(),
        options: format!(
            "{}, {:?}, G-buffer {} positions + {} normals, culling {:?}, {:?}",
            a.scene.render.shading,
            options.specular,
            options.layout.position.name(),
            options.layout.normal.name(),
            options.culling,
            options.specialization
        ),
        frames: a.repeat,
        frame_median_ms: frame_median,
        passes,
    };
    print_table(&report);
    if let Some(path) = &a.json {
        let text = serde_json::to_string_pretty(&report).context("serialising the profile")?;
        std::fs::write(path, text).with_context(|| format!("{}: cannot write", path.display()))?;
    }
    Ok(())
}

fn print_table(r: &Report) {
    println!("{} — {}×{}, {} triangles, {} lights, {}", r.scene, r.width, r.height, r.triangles, r.lights, r.options);
    println!(
        "device: {}{}",
        r.device,
        r.lavapipe_threads.as_ref().map(|t| format!(", lavapipe threads: {t}")).unwrap_or_default()
    );
    let count = |c: Option<u64>| c.map_or("-".to_string(), |c| c.to_string());
    println!(
        "{:<18} {:>10} {:>10} {:>10} {:>7} {:>12} {:>12} {:>12}",
        "pass", "median ms", "min ms", "max ms", "share", "vertex inv.", "frag. inv.", "compute inv."
    );
    for p in &r.passes {
        println!(
            "{:<18} {:>10.3} {:>10.3} {:>10.3} {:>6.1}% {:>12} {:>12} {:>12}",
            p.pass,
            p.median_ms,
            p.min_ms,
            p.max_ms,
            100.0 * p.share,
            count(p.vertex_invocations),
            count(p.fragment_invocations),
            count(p.compute_invocations)
        );
    }
    println!("{:<18} {:>10.3}   (median of {} frames, GPU time of all passes)", "frame", r.frame_median_ms, r.frames);
}
