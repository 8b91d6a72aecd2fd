//! `illume bench perf`: the performance sweep, as CSV, chart and a summary table.

use super::{DeviceArgs, ForceArg};
use anyhow::Context as _;
use illume_lab::bench::perf::{self, PerfConfig, PerfRow, VARIANTS};
use std::path::{Path, PathBuf};

#[derive(clap::Subcommand)]
pub enum Bench {
    /// Light-count, triangle-count and resolution scaling: culled, brute force, forward, CPU
    Perf(PerfArgs),
    /// Accuracy of every G-buffer layout against RGBA32F on the built-in scenes
    Gbuffer(GbufferArgs),
    /// --shading auto vs all-Phong, all-Gouraud, all-flat: frame time and error vs the f64 truth
    Auto(AutoArgs),
    /// `illume batch` vs a loop of `illume render` processes: images/s, overlap, peak RSS
    Batch(BatchArgs),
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
pub struct BatchArgs {
    /// Jobs per run (they cycle through the scenes)
    #[arg(long, default_value_t = 200)]
    jobs: usize,
    /// Image sizes, WIDTHxHEIGHT, comma-separated
    #[arg(long, value_delimiter = ',', default_value = "320x240,640x480")]
    sizes: Vec<String>,
    /// Scenes (default: the scenes in assets/)
    #[arg(long, value_delimiter = ',')]
    scenes: Vec<PathBuf>,
    /// Also a batch run of this many jobs at the first size, for peak RSS against the first run
    #[arg(long)]
    rss_jobs: Option<usize>,
    /// Encode-and-write threads of the batch runs
    #[arg(long, default_value_t = 2)]
    workers: usize,
    /// Also write the rows as JSON here
    #[arg(long)]
    json: Option<PathBuf>,
    #[command(flatten)]
    force: ForceArg,
}

fn run_batch(a: BatchArgs) -> anyhow::Result<()> {
    use illume_lab::bench::batch::{measure, BatchBenchConfig};
    anyhow::ensure!((1..=100_000).contains(&a.jobs), "--jobs {} is out of range (1 to 100000)", a.jobs);
    let sizes = a
        .sizes
        .iter()
        .map(|s| {
            let (w, h) = s.split_once('x').with_context(|| format!("--sizes: {s} is not WIDTHxHEIGHT"))?;
            let (w, h) = (w.parse::<u32>()?, h.parse::<u32>()?);
            illume::options::check_size(w, h, illume::options::MAX_SIDE)?;
            Ok((w, h))
        })
        .collect::<anyhow::Result<Vec<_>>>()?;
    let policy = illume::output::Policy { replace: a.force.replace(), ..Default::default() };
    // Before the runs: a JSON path that may not be replaced costs nothing.
    if let Some(path) = &a.json {
        illume::output::check_path(path, &policy)?;
    }
    let assets = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets");
    let scenes =
        if a.scenes.is_empty() { vec![assets.join("default.gltf"), assets.join("examples/conventions.gltf")] } else { a.scenes };
    let cfg = BatchBenchConfig {
        exe: std::env::current_exe().context("the illume binary's path")?,
        scenes,
        jobs: a.jobs,
        sizes,
        rss_jobs: a.rss_jobs,
        workers: a.workers,
    };
    let threads = std::env::var("LP_NUM_THREADS")
        .map(|v| illume::scene::printable(&v).into_owned())
        .unwrap_or_else(|_| "lavapipe's default".into());
    let cores = std::thread::available_parallelism().map_or(0, |n| n.get());
    println!("illume bench batch: {} jobs over {} scenes; {cores} CPU cores, LP_NUM_THREADS {threads}", a.jobs, cfg.scenes.len());
    println!("| size | mode | images | wall s | images/s | steady ms/image | render ms | encode ms | steady / (render + encode) | peak RSS MiB |");
    println!("|---|---|---|---|---|---|---|---|---|---|");
    let opt = |v: Option<f64>, digits: usize| v.map_or("–".to_string(), |v| format!("{v:.digits$}"));
    let rows = measure(&cfg, |r| {
        let overlap = match (r.steady_ms, r.render_ms, r.encode_ms) {
            (Some(s), Some(g), Some(e)) => Some(s / (g + e)),
            _ => None,
        };
        println!(
            "| {}×{} | {} | {} | {:.2} | {:.1} | {} | {} | {} | {} | {} |",
            r.width,
            r.height,
            r.mode,
            r.images,
            r.wall_s,
            r.images_per_s,
            opt(r.steady_ms, 1),
            opt(r.render_ms, 1),
            opt(r.encode_ms, 1),
            opt(overlap, 2),
            opt(r.peak_rss_mib, 1)
        );
    })
    .map_err(anyhow::Error::msg)?;
    for &(w, h) in &cfg.sizes {
        let rate = |mode: &str| rows.iter().find(|r| (r.width, r.height) == (w, h) && r.mode == mode).map(|r| r.images_per_s);
        if let (Some(b), Some(l)) = (rate("batch"), rate("render loop")) {
            println!("{w}×{h}: batch is {:.1}× the render loop", b / l);
        }
    }
    if let (Some(n), Some(first), Some(last)) = (a.rss_jobs, rows.iter().find(|r| r.mode == "batch --json"), rows.last()) {
        if let (Some(a), Some(b)) = (first.peak_rss_mib, last.peak_rss_mib) {
            println!("peak RSS: {b:.1} MiB over {n} jobs vs {a:.1} MiB over {}: {:.2}×", first.images, b / a);
        }
    }
    if let Some(path) = &a.json {
        illume_lab::out_file::write(path, serde_json::to_string_pretty(&rows)?.as_bytes(), &policy)?;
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
    /// Frames per method (median)
    #[arg(long, visible_aliases = ["repeats", "repeat"], default_value_t = 5)]
    frames: usize,
    /// Tolerance for auto, in 1/255 units
    #[arg(long, default_value_t = 2.0)]
    tolerance: f64,
    #[command(flatten)]
    device: DeviceArgs,
}

fn run_auto(a: AutoArgs) -> anyhow::Result<()> {
    anyhow::ensure!((3..=4096).contains(&a.segments), "--segments {} is out of range (3 to 4096)", a.segments);
    anyhow::ensure!((1..=1000).contains(&a.frames), "--frames {} is out of range (1 to 1000)", a.frames);
    illume::options::check_size(a.width, a.height, illume::options::MAX_SIDE)?;
    let ctx = a.device.context()?;
    let rows = illume_lab::bench::auto::run(&ctx, a.segments, (a.width, a.height), a.frames, a.tolerance)?;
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
    /// A small sweep (one small resolution, 1–64 lights, 3 frames per point): a smoke check whose
    /// numbers are not the full sweep's
    #[arg(long)]
    quick: bool,
    /// Frames per point (median; the CSV has their spread)
    #[arg(long, visible_aliases = ["repeats", "repeat"])]
    frames: Option<usize>,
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
    force: ForceArg,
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
        Bench::Batch(a) => run_batch(a),
        Bench::Wall(a) => run_wall(a),
    }
}

fn run_perf(a: PerfArgs) -> anyhow::Result<()> {
    let mut config = if a.quick { PerfConfig::quick() } else { PerfConfig::default() };
    if let Some(r) = a.frames {
        anyhow::ensure!((1..=1000).contains(&r), "--frames {r} is out of range (1 to 1000)");
        config.repeats = r;
    }
    if a.quick {
        eprintln!(
            "bench: warning: --quick measures {}×{} with {} frame{} per point: a smoke check, not numbers to compare with \
             the README's tables (the full sweep at 1280×720 and 1920×1080)",
            config.resolutions[0].0,
            config.resolutions[0].1,
            config.repeats,
            if config.repeats == 1 { "" } else { "s" }
        );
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
    let policy = illume::output::Policy { replace: a.force.replace(), ..Default::default() };
    // Before the sweep: a file that may not be replaced costs nothing.
    for name in ["perf.csv", "perf.png", "perf.svg", "perf.md"] {
        illume::output::check_path(&a.out_dir.join(name), &policy)?;
    }
    let ctx = a.device.context()?;
    if ctx.device.is_lavapipe() {
        eprintln!("bench: lavapipe threads: {}", illume_lab::profile::LavapipeThreads::current());
    }
    let rows = perf::run(&ctx, &config, |done, total| eprintln!("bench: {done}/{total} points"))?;
    perf::write_csv(&a.out_dir.join("perf.csv"), &rows, &policy)?;
    illume_lab::bench::plot::write_png(&a.out_dir.join("perf.png"), &rows, &policy)?;
    illume_lab::bench::plot::write_svg(&a.out_dir.join("perf.svg"), &rows, &policy)?;
    let md = summary(&rows);
    illume_lab::out_file::write(&a.out_dir.join("perf.md"), md.as_bytes(), &policy)?;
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
