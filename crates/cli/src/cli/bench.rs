//! `illume bench perf`: the performance sweep, as CSV, chart and a summary table.

use super::DeviceArgs;
use anyhow::Context as _;
use illume_lab::bench::perf::{self, PerfConfig, PerfRow, VARIANTS};
use std::path::PathBuf;

#[derive(clap::Subcommand)]
pub enum Bench {
    /// Light-count, triangle-count and resolution scaling: culled, brute force, forward, CPU
    Perf(PerfArgs),
    /// Accuracy of every G-buffer layout against RGBA32F on the built-in scenes
    Gbuffer(GbufferArgs),
    /// --shading auto vs all-Phong, all-Gouraud, all-flat: frame time and error vs the f64 truth
    Auto(AutoArgs),
    /// Brute-force lighting rate: a wall filling the view, point lights without range, culling off
    Wall(WallArgs),
}

#[derive(clap::Args)]
pub struct WallArgs {
    #[arg(long, default_value_t = 1920)]
    width: u32,
    #[arg(long, default_value_t = 1080)]
    height: u32,
    #[arg(long, default_value_t = 64)]
    lights: usize,
    /// Measured frames (median), after one warm-up frame
    #[arg(long, default_value_t = 5)]
    frames: usize,
    /// Alternate every frame with one whose light loop is not unrolled (as --no-specialize's loop),
    /// and report the median of the per-pair ratios
    #[arg(long)]
    compare_loop: bool,
    #[command(flatten)]
    device: DeviceArgs,
}

fn run_wall(a: WallArgs) -> anyhow::Result<()> {
    anyhow::ensure!((1..=4096).contains(&a.lights), "--lights {} is out of range (1 to 4096)", a.lights);
    anyhow::ensure!((1..=1000).contains(&a.frames), "--frames {} is out of range (1 to 1000)", a.frames);
    illume::options::check_size(a.width, a.height, illume::options::MAX_SIDE)?;
    let ctx = a.device.context()?;
    let config = illume_lab::bench::wall::WallConfig {
        width: a.width,
        height: a.height,
        lights: a.lights,
        frames: a.frames,
        compare_loop: a.compare_loop,
    };
    let r = illume_lab::bench::wall::run(&ctx, &config)?;
    println!("wall, {}×{}, {} point lights, culling off, {}", r.width, r.height, r.lights, r.device);
    let ms: Vec<String> = r.lighting_ms.iter().map(|ms| format!("{ms:.1}")).collect();
    println!("lighting ms per frame: {}", ms.join(" "));
    println!(
        "lighting {:.1} ms (median of {}), {} covered pixels, {:.3} G pixel-lights/s",
        r.median_lighting_ms,
        r.lighting_ms.len(),
        r.covered_pixels,
        r.pixel_lights_per_s * 1e-9
    );
    if let Some(l) = &r.loop_side {
        let ms: Vec<String> = l.lighting_ms.iter().map(|ms| format!("{ms:.1}")).collect();
        println!("not unrolled, alternating: lighting ms per frame: {}", ms.join(" "));
        println!(
            "not unrolled: lighting {:.1} ms (median), {:.3} G pixel-lights/s; default ÷ not unrolled: median ratio {:.3} over {} pairs, default faster in {}",
            l.median_lighting_ms,
            l.pixel_lights_per_s * 1e-9,
            l.median_ratio,
            l.lighting_ms.len(),
            l.default_faster
        );
    }
    Ok(())
}

#[derive(clap::Args)]
pub struct GbufferArgs {
    #[arg(long, default_value_t = 640)]
    width: u32,
    #[arg(long, default_value_t = 400)]
    height: u32,
    #[command(flatten)]
    device: DeviceArgs,
}

fn run_gbuffer(a: GbufferArgs) -> anyhow::Result<()> {
    illume::options::check_size(a.width, a.height, illume::options::MAX_SIDE)?;
    let ctx = a.device.context()?;
    let rows = illume_lab::bench::gbuffer::measure(&ctx, a.width, a.height)?;
    println!("G-buffer layouts vs RGBA32F positions + normals, Phong, {}×{}, {}", a.width, a.height, ctx.device.info.name);
    println!("| layout | bytes/pixel | max error (/255) | worst scene |\n|---|---|---|---|");
    for r in &rows {
        println!("| {} | {} | {:.3} | {} |", r.layout, r.bytes_per_pixel, r.max_error * 255.0, r.worst_scene);
    }
    Ok(())
}

#[derive(clap::Args)]
pub struct AutoArgs {
    #[arg(long, default_value_t = 128)]
    segments: u32,
    #[arg(long, default_value_t = 1280)]
    width: u32,
    #[arg(long, default_value_t = 720)]
    height: u32,
    #[arg(long, default_value_t = 5)]
    repeats: usize,
    /// Tolerance for auto, in 1/255 units
    #[arg(long, default_value_t = 2.0)]
    tolerance: f64,
    #[command(flatten)]
    device: DeviceArgs,
}

fn run_auto(a: AutoArgs) -> anyhow::Result<()> {
    anyhow::ensure!((3..=4096).contains(&a.segments), "--segments {} is out of range (3 to 4096)", a.segments);
    anyhow::ensure!((1..=1000).contains(&a.repeats), "--repeats {} is out of range (1 to 1000)", a.repeats);
    illume::options::check_size(a.width, a.height, illume::options::MAX_SIDE)?;
    let ctx = a.device.context()?;
    let rows = illume_lab::bench::auto::run(&ctx, a.segments, (a.width, a.height), a.repeats, a.tolerance)?;
    println!("auto scene, {} segments, {}×{}, {}", a.segments, a.width, a.height, ctx.device.info.name);
    println!("| method | frame ms (median) | p99 error (/255) | RMSE (/255) | within 2/255 |\n|---|---|---|---|---|");
    for r in &rows {
        println!("| {} | {:.1} | {:.2} | {:.3} | {:.3} % |", r.method, r.frame_ms, r.p99_255, r.rmse_255, 100.0 * r.within_2_255);
    }
    if let Some(r) = rows.iter().find(|r| !r.plan.is_empty()) {
        println!("auto plan: {}", r.plan);
    }
    Ok(())
}

#[derive(clap::Args)]
pub struct PerfArgs {
    /// Where to write perf.csv, perf.png, perf.svg, perf.md
    #[arg(long, default_value = "bench")]
    out_dir: PathBuf,
    /// A small sweep (one small resolution, 1–64 lights) for a quick check
    #[arg(long)]
    quick: bool,
    /// Frames per point (median)
    #[arg(long)]
    repeats: Option<usize>,
    /// Light counts, comma-separated
    #[arg(long, value_delimiter = ',')]
    lights: Option<Vec<usize>>,
    /// Resolutions, comma-separated WIDTHxHEIGHT (e.g. 1920x1080)
    #[arg(long, value_delimiter = ',', value_parser = parse_resolution)]
    resolutions: Option<Vec<(u32, u32)>>,
    /// Sphere tessellations (segments) for the triangle-count experiment; empty to skip it
    #[arg(long, value_delimiter = ',', num_args = 0..)]
    segments: Option<Vec<u32>>,
    /// Skip the brute-force, forward and CPU variants above this many pixel-light evaluations
    #[arg(long)]
    max_brute_evaluations: Option<f64>,
    #[command(flatten)]
    device: DeviceArgs,
}

fn parse_resolution(s: &str) -> Result<(u32, u32), String> {
    let (w, h) = s.split_once(['x', '×']).ok_or_else(|| format!("{s:?} is not WIDTHxHEIGHT"))?;
    let parse = |v: &str| v.trim().parse::<u32>().ok().filter(|n| (1..=16384).contains(n));
    match (parse(w), parse(h)) {
        (Some(w), Some(h)) => Ok((w, h)),
        _ => Err(format!("{s:?}: width and height must be whole numbers from 1 to 16384")),
    }
}

pub fn run(b: Bench) -> anyhow::Result<()> {
    match b {
        Bench::Perf(a) => run_perf(a),
        Bench::Auto(a) => run_auto(a),
        Bench::Gbuffer(a) => run_gbuffer(a),
        Bench::Wall(a) => run_wall(a),
    }
}

fn run_perf(a: PerfArgs) -> anyhow::Result<()> {
    let mut config = if a.quick { PerfConfig::quick() } else { PerfConfig::default() };
    if let Some(r) = a.repeats {
        anyhow::ensure!((1..=1000).contains(&r), "--repeats {r} is out of range (1 to 1000)");
        config.repeats = r;
    }
    if let Some(l) = a.lights {
        anyhow::ensure!(l.iter().all(|&n| n <= 1 << 20), "--lights: at most 1048576 lights");
        config.light_counts = l;
    }
    if let Some(r) = a.resolutions {
        config.resolutions = r;
    }
    if let Some(s) = a.segments {
        anyhow::ensure!(s.iter().all(|&n| (3..=4096).contains(&n)), "--segments: each from 3 to 4096");
        config.segments = s;
    }
    if let Some(m) = a.max_brute_evaluations {
        config.max_brute_evaluations = m;
    }
    std::fs::create_dir_all(&a.out_dir).with_context(|| format!("{}: cannot create", a.out_dir.display()))?;
    let ctx = a.device.context()?;
    if ctx.device.is_lavapipe() {
        eprintln!("bench: lavapipe threads: {}", super::profile::lavapipe_threads());
    }
    let rows = perf::run(&ctx, &config, |done, total| eprintln!("bench: {done}/{total} points"))?;
    perf::write_csv(&a.out_dir.join("perf.csv"), &rows)?;
    illume_lab::bench::plot::write_png(&a.out_dir.join("perf.png"), &rows)?;
    illume_lab::bench::plot::write_svg(&a.out_dir.join("perf.svg"), &rows)?;
    let md = summary(&rows);
    std::fs::write(a.out_dir.join("perf.md"), &md)?;
    println!("{md}");
    Ok(())
}

/// Markdown tables: frame time per light count (one table per resolution), and triangle scaling.
fn summary(rows: &[PerfRow]) -> String {
    let mut out = String::new();
    let device = rows.first().map(|r| r.device.as_str()).unwrap_or("?");
    let mut res: Vec<(u32, u32)> = rows.iter().filter(|r| r.experiment == "lights").map(|r| (r.width, r.height)).collect();
    res.sort();
    res.dedup();
    let cell = |r: Option<&PerfRow>| r.map_or("—".into(), |r| format!("{:.1} ms", r.frame_ms));
    for (w, h) in res {
        let columns = ["lights"]
            .iter()
            .chain(&VARIANTS)
            .copied()
            .chain([
                "culled lighting (tile culling + lighting passes)",
                "culled lighting ÷ CPU (median of paired frames)",
                "culled Gpix·light/s (brute-force equiv.)",
                "lights per pixel: tile list / reaching",
            ])
            .collect::<Vec<_>>();
        out += &format!(
            "\n#### {w}×{h}, {device}: frame time (GPU passes; CPU baseline: its lighting loop)\n\n| {} |\n|{}\n",
            columns.join(" | "),
            "---|".repeat(columns.len())
        );
        let mut counts: Vec<usize> =
            rows.iter().filter(|r| r.experiment == "lights" && (r.width, r.height) == (w, h)).map(|r| r.lights).collect();
        counts.dedup();
        for n in counts {
            let find = |v: &str| {
                rows.iter().find(|r| r.experiment == "lights" && (r.width, r.height) == (w, h) && r.lights == n && r.variant == v)
            };
            let culled = find(VARIANTS[0]);
            out += &format!(
                "| {n} | {} | {} | {} | {} | {} |\n",
                VARIANTS.iter().map(|v| cell(find(v))).collect::<Vec<_>>().join(" | "),
                culled.map_or("—".into(), |r| format!("{:.1} ms", r.lighting_ms)),
                culled.and_then(|r| r.lighting_vs_cpu).map_or("—".into(), |x| format!("{x:.2}")),
                culled.map_or("—".into(), |r| format!("{:.2}", r.pixel_lights_per_s * 1e-9)),
                culled.map_or("—".into(), |r| format!("{:.1} / {:.1}", r.tile_list_lights, r.reaching_lights))
            );
        }
    }
    out += "\n#### Triangle scaling (deferred, culled)\n\n| triangles | resolution | lights | G-buffer ms | lighting ms | frame ms |\n|---|---|---|---|---|---|\n";
    for r in rows.iter().filter(|r| r.experiment == "triangles" && r.variant == VARIANTS[0]) {
        out += &format!(
            "| {} | {}×{} | {} | {:.1} | {:.1} | {:.1} |\n",
            r.triangles, r.width, r.height, r.lights, r.geometry_ms, r.lighting_ms, r.frame_ms
        );
    }
    out
}
