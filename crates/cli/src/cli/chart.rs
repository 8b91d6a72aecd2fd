//! `illume chart`: the speed-vs-accuracy sweep (crates/lab/src/chart/) and its files: chart.csv,
//! chart.png, chart.svg, summary.json and summary.md in --out-dir.

use super::{named, DeviceArgs, ForceArg};
use anyhow::{bail, Context as _};
use illume::options::ShadingMethod;
use illume::SpecularModel;
use illume_lab::chart::{self, ChartScene, Summary, SweepConfig};
use std::path::PathBuf;
use std::time::Instant;

/// The files the chart writes into its folder.
const FILES: [&str; 5] = ["chart.csv", "chart.svg", "chart.png", "summary.json", "summary.md"];

/// Largest tessellation accepted: 4096 segments is already ~33 M sphere triangles.
const MAX_SEGMENTS: u32 = 4096;

#[derive(clap::Args)]
pub struct Args {
    /// Folder for chart.csv, chart.png, chart.svg, summary.json and summary.md (created if missing)
    #[arg(long, default_value = "chart")]
    out_dir: PathBuf,
    /// Small sweep for tests and CI: 3 tessellations, one G-buffer layout, one specular model, 160×120
    #[arg(long)]
    quick: bool,
    /// Image width (default 640, --quick 160)
    #[arg(long)]
    width: Option<u32>,
    /// Image height (default 480, --quick 120)
    #[arg(long)]
    height: Option<u32>,
    /// Timed frames per point, after one warm-up frame; the median is reported (default 5, --quick 1)
    #[arg(long, visible_aliases = ["frames", "repeat"])]
    repeats: Option<u32>,
    /// Tessellations: segments around each sphere's equator (default 8,16,32,64,128,256,512)
    #[arg(long, value_delimiter = ',')]
    segments: Vec<u32>,
    /// Shading methods (default flat,gouraud,phong; forward is the single-pass baseline)
    #[arg(long, value_parser = named::<ShadingMethod>(), value_delimiter = ',')]
    methods: Vec<ShadingMethod>,
    /// Specular models (default both; --quick blinn-phong)
    #[arg(long, value_parser = named::<SpecularModel>(), value_delimiter = ',')]
    specular: Vec<SpecularModel>,
    /// Built-in scenes (default both)
    #[arg(long, value_parser = named::<ChartScene>(), value_delimiter = ',')]
    scenes: Vec<ChartScene>,
    #[command(flatten)]
    force: ForceArg,
    #[command(flatten)]
    device: DeviceArgs,
}

fn config(a: &Args) -> anyhow::Result<SweepConfig> {
    let mut c = if a.quick { SweepConfig::quick() } else { SweepConfig::default() };
    c.width = a.width.unwrap_or(c.width);
    c.height = a.height.unwrap_or(c.height);
    c.repeats = a.repeats.unwrap_or(c.repeats);
    if !a.segments.is_empty() {
        c.segments = a.segments.clone();
    }
    if !a.methods.is_empty() {
        c.methods = a.methods.clone();
    }
    if !a.specular.is_empty() {
        c.speculars = a.specular.clone();
    }
    if !a.scenes.is_empty() {
        c.scenes = a.scenes.clone();
    }
    if let Some(&s) = c.segments.iter().find(|&&s| !(3..=MAX_SEGMENTS).contains(&s)) {
        bail!("--segments {s} is out of range 3..={MAX_SEGMENTS}");
    }
    if !(1..=1000).contains(&c.repeats) {
        bail!("--repeats {} is out of range 1..=1000", c.repeats);
    }
    illume::options::check_size(c.width, c.height, illume::options::MAX_SIDE)?;
    c.segments.sort_unstable();
    c.segments.dedup();
    Ok(c)
}

pub fn run(a: Args) -> anyhow::Result<()> {
    let config = config(&a)?;
    std::fs::create_dir_all(&a.out_dir).with_context(|| format!("{}: cannot create the output folder", a.out_dir.display()))?;
    let policy = illume::output::Policy { replace: a.force.replace(), ..Default::default() };
    // Before the sweep: a file that may not be replaced costs nothing.
    for name in FILES {
        illume::output::check_path(&a.out_dir.join(name), &policy)?;
    }
    let ctx = a.device.context()?;
    let total = config.point_count();
    eprintln!(
        "illume chart: {total} points on {} at {}×{}, {} timed frames each (LP_NUM_THREADS {})",
        ctx.device.info.name,
        config.width,
        config.height,
        config.repeats,
        std::env::var("LP_NUM_THREADS").map(|v| illume::scene::printable(&v).into_owned()).unwrap_or_else(|_| "unset".into())
    );
    let start = Instant::now();
    let mut done = 0;
    let rows = chart::run_sweep(&ctx, &config, &mut |r| {
        done += 1;
        let layout =
            if r.position_encoding == "n/a" { String::new() } else { format!(" {}/{}", r.position_encoding, r.normal_encoding) };
        eprintln!(
            "[{done:3}/{total}] {} {} {}{layout} {:4} seg: {:8.3} ms, RMSE {:.5}, max {:.4}, highlight loss {:5.1} %",
            r.scene,
            r.specular,
            r.method,
            r.segments,
            r.frame_ms,
            r.rmse,
            r.max_error,
            100.0 * r.highlight_loss
        );
    })?;
    let wall_s = start.elapsed().as_secs_f64();
    let dir = &a.out_dir;
    chart::write_csv(&dir.join("chart.csv"), &rows, &policy)?;
    chart::write_svg(&dir.join("chart.svg"), &rows, &policy)?;
    chart::write_png(&dir.join("chart.png"), &rows, &policy)?;
    let summary = Summary::new(&rows, config.repeats, wall_s);
    chart::write_summary(dir, &summary, &policy)?;
    println!("{}", summary.markdown());
    eprintln!(
        "illume chart: wrote chart.csv, chart.png, chart.svg, summary.json, summary.md to {} in {wall_s:.0} s",
        illume::error::shown(dir)
    );
    Ok(())
}
