//! `illume batch`: many images on one device, from a JSON Lines manifest (`illume batch jobs.jsonl`,
//! `-` for standard input) or a list of scenes (`illume batch a.gltf b.glb -o 'out/{scene}.png'`).
//! The render flags are the defaults of every job. docs/batch.md has the manifest format and the
//! Slurm and Kubernetes set-ups.
//!
//! Exit status: 0 every image done (or skipped), 1 some images failed, 2 a usage or manifest error
//! (nothing rendered), 3 the device failed (the run stopped; every image written is complete).

use super::{named, DeviceArgs, ForceArg, RenderArgs};
use illume::aov::Aov;
use illume::batch::expand::{expand_with, ExpandOptions, Expansion, DEFAULT_MAX_IMAGES};
use illume::batch::manifest::{self, CameraSpec, Job, JobSpec};
use illume::batch::run::{run as run_batch, ImageReport, RunOptions, Status};
use illume::batch::shard::Shard;
use illume::error::shown;
use illume::options::{Culling, Named};
use illume::output::{ExrCompression, PngCompression, Transfer};
use illume::scene::overrides::LightSource;
use illume::scene::printable;
use illume::vulkan::DeviceProfile;
use std::io::{IsTerminal, Read, Write};
use std::path::{Path, PathBuf};
use std::time::Instant;

pub const EXIT_SOME_FAILED: i32 = 1;
pub const EXIT_USAGE: i32 = 2;
pub const EXIT_DEVICE: i32 = 3;

#[derive(clap::Args)]
pub struct Args {
    /// A job manifest (JSON Lines; - for standard input), or the scenes (.gltf, .glb) to render with -o
    #[arg(required = true)]
    inputs: Vec<PathBuf>,
    /// Output path or template ({scene}: file stem, {camera}, {index}: the job's line): every job's default
    #[arg(short, long)]
    output: Option<String>,
    #[command(flatten)]
    render: RenderArgs,
    /// PNG encoding (EXR is always linear)
    #[arg(long, value_parser = named::<Transfer>(), default_value = Transfer::default().name())]
    transfer: Transfer,
    /// PNG compression
    #[arg(long, value_parser = named::<PngCompression>(), default_value = PngCompression::Fast.name())]
    png_compression: PngCompression,
    /// EXR compression of images and AOV files (every choice lossless)
    #[arg(long, value_parser = named::<ExrCompression>(), default_value = ExrCompression::default().name())]
    exr_compression: ExrCompression,
    /// Where the lights come from (default: the scene's, the default rig when it has none)
    #[arg(long, value_parser = named::<LightSource>())]
    lights: Option<LightSource>,
    /// A light added to every job, as `illume render --light` takes it (repeatable)
    #[arg(long = "light", value_name = "KIND,KEY=VALUE,...", allow_hyphen_values = true)]
    light: Vec<String>,
    /// Ambient intensity I_a, replacing the scene's
    #[arg(long, value_name = "R,G,B", value_parser = super::lighting_args::rgb, allow_hyphen_values = true)]
    ambient: Option<[f64; 3]>,
    /// Background colour, replacing the scene's
    #[arg(long, value_name = "R,G,B", value_parser = super::lighting_args::rgb, allow_hyphen_values = true)]
    background: Option<[f64; 3]>,
    /// Multiply the linear result by 2^EV before encoding
    #[arg(long, value_name = "EV", allow_hyphen_values = true)]
    exposure: Option<f64>,
    /// AOVs to write as EXR layers, comma-separated: depth, normal, position, albedo, material, mesh, coverage
    #[arg(long, value_delimiter = ',', value_parser = named::<Aov>())]
    aov: Vec<Aov>,
    /// Where AOVs go: an .exr path or template ({aov}: one file per AOV); default: the output itself
    /// when it is an .exr, else the output's path with .aov.exr
    #[arg(long)]
    aov_output: Option<String>,
    /// Also write the depth AOV as a 16-bit PNG beside the output (NAME.depth.png): each pixel
    /// round(depth × SCALE), clamped to 65535, 0 where nothing is hit (1000: millimetres in a metre scene)
    #[arg(long, value_name = "SCALE")]
    depth_png16: Option<f64>,
    /// Also write the depth AOV as a float32 NumPy array beside the output (NAME.depth.npy, H×W, +inf where nothing is hit)
    #[arg(long)]
    depth_npy: bool,
    /// Also write the camera each image was rendered through as JSON beside the output (NAME.json:
    /// K, camera_to_world, world_to_camera and their OpenCV-axes forms, projection, near, far, size)
    #[arg(long)]
    camera_json: bool,
    /// Skip jobs whose output already holds a complete image (resumes a killed run)
    #[arg(long)]
    skip_existing: bool,
    #[command(flatten)]
    force: ForceArg,
    /// Render only the images whose index ≡ K (mod N), counted after expansion; without it, a Slurm
    /// job array's or a Kubernetes Indexed Job's environment gives the shard
    #[arg(long)]
    shard: Option<String>,
    /// A Kubernetes Indexed Job's completion count (also ILLUME_SHARD_COUNT)
    #[arg(long)]
    shard_count: Option<u32>,
    /// The most images the manifest may expand into, every shard's together (counted before any is made)
    #[arg(long, value_name = "N", default_value_t = DEFAULT_MAX_IMAGES)]
    max_images: usize,
    /// Threads that encode and write images while the next renders (at most one per hardware thread)
    #[arg(long, default_value_t = 2)]
    workers: usize,
    /// Scenes kept loaded and uploaded at once
    #[arg(long, default_value_t = 2)]
    resident_scenes: usize,
    /// Write a Chrome trace-event JSON of the run here (Perfetto, chrome://tracing): the render
    /// thread's phases, the GPU passes, the look-ahead loader and each worker on rows of their own
    #[arg(long)]
    trace: Option<PathBuf>,
    /// One JSON line per image on standard output (and one first line naming the shard)
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    device: DeviceArgs,
}

/// The exit status of the run (see the module's documentation).
pub fn run(a: Args) -> i32 {
    // A panic (a bug) in one image fails that image, which its report says; the hook keeps what
    // Rust prints of it to one line.
    std::panic::set_hook(Box::new(|info| {
        let text = info.to_string().replace('\n', " ");
        eprintln!("illume: internal error (a bug): {}", illume::scene::printable(&text));
    }));
    match prepare(&a) {
        Ok((jobs, expansion, shard, profile, source)) => render(&a, &jobs, &expansion, shard, profile, source.as_deref()),
        Err(e) => {
            eprintln!("illume: {}", printable(&format!("{e:#}").replace('\n', " ")));
            EXIT_USAGE
        }
    }
}

/// The render flags as every job's defaults.
fn defaults(a: &Args) -> anyhow::Result<JobSpec> {
    let r = &a.render;
    anyhow::ensure!(!(r.no_culling && r.culling_in_pass), "--no-culling and --culling-in-pass contradict each other");
    let culling = if r.no_culling {
        Culling::Off
    } else if r.culling_in_pass {
        Culling::InPass
    } else {
        Culling::TilePass
    };
    let camera = r.camera.as_ref().map(|c| c.parse::<usize>().map_or_else(|_| CameraSpec::Name(c.clone()), CameraSpec::Index));
    Ok(JobSpec {
        scene: None,
        output: a.output.clone(),
        camera,
        orbit: None,
        width: Some(r.width),
        height: Some(r.height),
        shading: Some(r.shading.name().to_string()),
        tolerance: Some(r.tolerance),
        specular: Some(r.specular.name().into()),
        gbuffer_position: Some(r.gbuffer_position.name().into()),
        gbuffer_normal: Some(r.gbuffer_normal.name().into()),
        culling: Some(culling.name().into()),
        specialize: Some(!r.no_specialize),
        transfer: Some(a.transfer.name().into()),
        time: r.time,
        frames: None,
        animation: r.animation.clone(),
        lights: a.lights.map(|l| l.name().to_string()),
        light: (!a.light.is_empty()).then(|| a.light.clone()),
        ambient: a.ambient,
        background: a.background,
        exposure: a.exposure,
        aov: (!a.aov.is_empty()).then(|| a.aov.iter().map(|v| v.name().to_string()).collect()),
        aov_output: a.aov_output.clone(),
        exr_compression: Some(a.exr_compression.name().into()),
        depth_png16: a.depth_png16,
        depth_npy: a.depth_npy.then_some(true),
        camera_json: a.camera_json.then_some(true),
    })
}

/// Parses the manifest (or the scene list), expands it into images and picks the shard, before
/// any device is touched: every error here is a usage or manifest error.
/// Whether `p` names a scene (a `.gltf` or `.glb`), not a manifest.
fn is_scene_path(p: &Path) -> bool {
    matches!(p.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).as_deref(), Some("gltf" | "glb"))
}

/// What a run needs before its device: the jobs, their images, this shard, the device profile
/// (read first, so that a bad one is a usage error before any scene is read), and the manifest's
/// name for messages (None for scenes on the command line).
type Prepared = (Vec<Job>, Expansion, Shard, Option<DeviceProfile>, Option<String>);

fn prepare(a: &Args) -> anyhow::Result<Prepared> {
    let profile = a.device.profile()?;
    let defaults = defaults(a)?;
    let (jobs, name, source) = if a.inputs.iter().all(|p| is_scene_path(p)) {
        anyhow::ensure!(
            a.output.is_some(),
            "scenes given without -o/--output (a path or a template such as 'out/{{scene}}.png')"
        );
        let cwd = Path::new(".");
        let lines: Vec<String> = a.inputs.iter().map(|p| serde_json::json!({ "scene": p }).to_string()).collect();
        let name = "the command line's scene".to_string();
        (manifest::parse(&lines.join("\n"), &defaults, cwd, &name)?, name, None)
    } else {
        let [path] = a.inputs.as_slice() else {
            anyhow::bail!("give one manifest (.jsonl, or - for standard input) or only scenes (.gltf, .glb)");
        };
        let (text, base, name) = if path == Path::new("-") {
            let mut text = String::new();
            std::io::stdin().read_to_string(&mut text)?;
            (text, PathBuf::from("."), "standard input".to_string())
        } else {
            let text = std::fs::read_to_string(path)
                .map_err(|e| anyhow::anyhow!("{}: cannot read the manifest: {e}", path.display()))?;
            let base = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new(".")).to_path_buf();
            (text, base, path.display().to_string())
        };
        (manifest::parse(&text, &defaults, &base, &name)?, name.clone(), Some(name))
    };
    // Before any scene is read (expanding `camera: "all"` reads them): the folders the outputs name
    // up to their first placeholder can be made, and the trace's path (again below with the images'
    // paths). Nothing is made yet: a manifest error below leaves no folder behind.
    for job in &jobs {
        check_creatable(&fixed_folder(&job.output))?;
    }
    if let Some(path) = &a.trace {
        let dir = path.parent().unwrap_or(Path::new(""));
        check_creatable(dir)?;
        if dir.as_os_str().is_empty() || dir.is_dir() {
            trace_files(a, &jobs, None).check(path)?;
        }
    }
    let shard = match &a.shard {
        Some(s) => Shard::parse(s)?,
        None => Shard::from_env(|k| std::env::var(k).ok(), a.shard_count)?,
    };
    let load = a.render.load_options();
    let options = ExpandOptions { max_images: a.max_images, shard, host_memory: mem_available() };
    let expansion =
        expand_with(&jobs, |scene| Ok(illume::scene::load_with(scene, &load)?.cameras.len()), &options).map_err(|e| {
            let e = e.to_string();
            let hint = if e.contains("more than the limit of") { " (--max-images raises it)" } else { "" };
            let sep = if e.starts_with("line ") { " " } else { ": " };
            anyhow::anyhow!("{}{sep}{e}{hint}", illume::scene::printable(&name))
        })?;
    let images = &expansion.images;
    // Output folders are created before rendering, so that an output that cannot be written is
    // found now rather than after the frame is rendered.
    for image in images.iter().filter(|i| shard.takes(i.index)) {
        if let Some(dir) = image.output.parent().filter(|d| !d.as_os_str().is_empty()) {
            create_folder(dir)?;
            illume::output::remove_stale_once(dir);
        }
    }
    if let Some(path) = &a.trace {
        create_folder(path.parent().unwrap_or(Path::new("")))?;
        if let Some(line) = expansion.writes(path) {
            anyhow::bail!(
                "{}: is also this run's output (an image of the job on line {line}); each file is written once",
                shown(path)
            );
        }
        trace_files(a, &jobs, Some(&expansion)).check(path)?;
    }
    Ok((jobs, expansion, shard, profile, source))
}

/// The folder of an output template up to its first placeholder: what every image of the job has.
fn fixed_folder(template: &Path) -> PathBuf {
    let folder = template.parent().unwrap_or(Path::new(""));
    folder.components().take_while(|c| !c.as_os_str().to_string_lossy().contains('{')).collect()
}

/// Creates an output folder (and those above it) if it is missing.
fn create_folder(dir: &Path) -> anyhow::Result<()> {
    if dir.as_os_str().is_empty() {
        return Ok(());
    }
    std::fs::create_dir_all(dir).map_err(|e| anyhow::anyhow!("{}: cannot create the output folder: {e}", shown(dir)))
}

/// Fails where `dir` could not be made: the nearest part of it that exists is not a folder.
fn check_creatable(dir: &Path) -> anyhow::Result<()> {
    let Some(existing) = dir.ancestors().filter(|p| !p.as_os_str().is_empty()).find(|p| std::fs::symlink_metadata(p).is_ok())
    else {
        return Ok(());
    };
    anyhow::ensure!(existing.is_dir(), "{}: cannot create the output folder: {} is not a folder", shown(dir), shown(existing));
    Ok(())
}

/// The manifest: a file no output of the run may replace.
fn manifest_of(a: &Args) -> Vec<PathBuf> {
    a.inputs.iter().filter(|p| !is_scene_path(p) && p.as_path() != Path::new("-")).cloned().collect()
}

/// What `--trace` may not replace: the manifest, the scenes and every image's files.
fn trace_files(a: &Args, jobs: &[Job], expansion: Option<&Expansion>) -> super::batch_trace::TraceFiles {
    let mut inputs = manifest_of(a);
    inputs.extend(jobs.iter().map(|j| j.scene.clone()));
    inputs.dedup();
    let images = expansion.map(|e| e.images.as_slice()).unwrap_or_default();
    let outputs = images.iter().flat_map(|i| i.files().map(Path::to_path_buf)).collect();
    super::batch_trace::TraceFiles { replace: a.force.replace(), inputs, outputs }
}

fn render(
    a: &Args,
    jobs: &[Job],
    expansion: &Expansion,
    shard: Shard,
    profile: Option<DeviceProfile>,
    source: Option<&str>,
) -> i32 {
    let images = &expansion.images;
    let total = images.len();
    let first = format!("{}: {total} of {} images", shard.describe(), expansion.total);
    let mut stdout = std::io::stdout().lock();
    if a.json {
        let _ = writeln!(
            stdout,
            "{}",
            serde_json::json!({ "shard": { "index": shard.index, "count": shard.count, "from": shard.describe() }, "images": total, "all_images": expansion.total })
        );
    } else {
        eprintln!("illume batch: {first}");
    }
    let ctx = match a.device.context_as(profile) {
        Ok(ctx) => ctx,
        Err(e) => {
            eprintln!("illume: {}", printable(&format!("{e:#}").replace('\n', " ")));
            return EXIT_DEVICE;
        }
    };
    let options = RunOptions {
        skip_existing: a.skip_existing,
        replace: a.force.replace(),
        png: a.png_compression,
        workers: a.workers.max(1),
        resident_scenes: a.resident_scenes.max(1),
        load: a.render.load_options(),
        // The manifest is an input too: no job's output may replace it.
        protected: manifest_of(a),
        host_memory: mem_available(),
    };
    if options.worker_threads() < a.workers {
        eprintln!(
            "illume: --workers {}: {} encode-and-write threads, one per hardware thread",
            a.workers,
            options.worker_threads()
        );
    }
    let start = Instant::now();
    let mut trace = a.trace.as_ref().map(|_| super::batch_trace::BatchTrace::new(start, options.worker_threads()));
    let bar = progress(total, a.json);
    let mut failures = 0;
    let mut report = |r: &ImageReport| {
        // The run gives each notice (a loader warning, a scene without lights lit by the default
        // rig) with the first image of its scene only.
        for notice in &r.notices {
            if !a.json {
                let line = format!("illume: {}: {}", shown(&tidy(&r.scene)), printable(notice));
                match &bar {
                    Some(bar) => bar.suspend(|| eprintln!("{line}")),
                    None => eprintln!("{line}"),
                }
            }
        }
        if matches!(r.status, Status::Failed { .. }) {
            failures += 1;
        }
        if let Some(t) = &mut trace {
            t.image(r);
        }
        if a.json {
            let _ = writeln!(stdout, "{}", json_line(r, source));
        } else if let Status::Failed { class, message } = &r.status {
            let line = format!(
                "illume: {}image {} ({}): {} error: {}",
                where_from(source, r.line),
                r.index,
                shown(&tidy(&r.output)),
                class.name(),
                printable(message)
            );
            match &bar {
                Some(bar) => bar.suspend(|| eprintln!("{line}")),
                None => eprintln!("{line}"),
            }
        }
        if let Some(bar) = &bar {
            bar.set_message(format!("{failures} failed"));
            bar.inc(1);
        }
    };
    let summary = run_batch(&ctx, jobs, images, shard, &options, &mut report);
    if let Some(bar) = &bar {
        bar.finish_and_clear();
    }
    if let (Some(path), Some(t)) = (&a.trace, &trace) {
        if let Err(e) = t.write(path, &trace_files(a, jobs, Some(expansion))) {
            eprintln!("illume: {}", printable(&e.to_string()));
        }
    }
    let seconds = start.elapsed().as_secs_f64();
    let summary = match summary {
        Ok(s) => s,
        Err(e) => {
            eprintln!("illume: {}", printable(&format!("{e:#}").replace('\n', " ")));
            return EXIT_DEVICE;
        }
    };
    let rate = (summary.ok as f64 / seconds.max(1e-9)) as f32;
    let line = format!(
        "{} ok, {} skipped, {} failed{} in {seconds:.1} s ({rate:.1} images/s)",
        summary.ok,
        summary.skipped,
        summary.failed,
        if summary.device_failed { ", stopped: the device failed" } else { "" }
    );
    if a.json {
        let _ = writeln!(
            stdout,
            "{}",
            serde_json::json!({ "summary": { "ok": summary.ok, "skipped": summary.skipped, "failed": summary.failed, "device_failed": summary.device_failed, "seconds": (seconds * 1e6).round() / 1e6 } })
        );
    } else {
        eprintln!("illume batch: {line}");
    }
    let validation = super::check_validation(&ctx);
    if let Err(e) = &validation {
        eprintln!("illume: {}", printable(&e.to_string()));
    }
    if summary.device_failed {
        EXIT_DEVICE
    } else if summary.failed > 0 || validation.is_err() {
        EXIT_SOME_FAILED
    } else {
        0
    }
}

/// The memory this process may still take now, the budget of one image with AOVs: the machine's
/// available memory (MemAvailable in /proc/meminfo), and under an address-space limit (`ulimit -v`,
/// `prlimit --as`) what is left of it. None where neither can be read (then nothing is checked).
fn mem_available() -> Option<u64> {
    let field = |file: &str, key: &str| -> Option<u64> {
        let text = std::fs::read_to_string(file).ok()?;
        let rest = text.lines().find_map(|l| l.strip_prefix(key))?;
        rest.split_whitespace().next()?.parse().ok()
    };
    let available = field("/proc/meminfo", "MemAvailable:").and_then(|kib| kib.checked_mul(1024));
    // "Max address space  <soft> <hard> bytes", the soft limit "unlimited" when there is none.
    let limit = field("/proc/self/limits", "Max address space");
    let used = field("/proc/self/status", "VmSize:").and_then(|kib| kib.checked_mul(1024));
    let left = limit.zip(used).map(|(limit, used)| limit.saturating_sub(used));
    match (available, left) {
        (Some(a), Some(l)) => Some(a.min(l)),
        (a, l) => a.or(l),
    }
}

/// A progress bar on standard error when it is a terminal (and standard output is not the JSON stream
/// it would interleave with).
fn progress(total: usize, json: bool) -> Option<indicatif::ProgressBar> {
    if !std::io::stderr().is_terminal() || (json && std::io::stdout().is_terminal()) {
        return None;
    }
    let bar = indicatif::ProgressBar::new(total as u64);
    let style = indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} images, {per_sec}, ETA {eta}, {msg}").ok()?;
    bar.set_style(style);
    Some(bar)
}

/// Where a failed image's job is: `jobs.jsonl line 3: ` (nothing for scenes on the command line,
/// whose messages name the scene).
fn where_from(source: Option<&str>, line: usize) -> String {
    source.map_or_else(String::new, |name| format!("{} line {line}: ", printable(name)))
}

/// A path as a reader of the report wants it: `.` components dropped and `x/..` pairs folded, as
/// written (no file system is asked). A manifest in the current folder so gives its outputs as
/// written (`out/x.png`, not `./out/x.png`), one elsewhere the joined path without detours
/// (`data/../out/x.png` is `out/x.png`); leading `..` and absolute paths stay.
fn tidy(path: &Path) -> PathBuf {
    use std::path::Component;
    let mut out = PathBuf::new();
    for c in path.components() {
        match c {
            Component::CurDir => {}
            Component::ParentDir if matches!(out.components().next_back(), Some(Component::Normal(_))) => {
                out.pop();
            }
            c => out.push(c),
        }
    }
    if out.as_os_str().is_empty() {
        out.push(".");
    }
    out
}

/// A time in milliseconds to the microsecond (3 decimals), as the JSON number it is.
fn micros(ms: f64) -> f64 {
    (ms * 1e3).round() / 1e3
}

fn json_line(r: &ImageReport, source: Option<&str>) -> serde_json::Value {
    let (status, error) = match &r.status {
        Status::Ok => ("ok", serde_json::Value::Null),
        Status::Skipped => ("skipped", serde_json::Value::Null),
        Status::Failed { class, message } => (
            "failed",
            serde_json::json!({ "class": class.name(), "message": format!("{}{message}", where_from(source, r.line)) }),
        ),
    };
    let m = &r.ms;
    let path = |p: &Path| tidy(p).display().to_string();
    // Every file by name (`color`, each AOV, the sidecars), from the one list the run writes.
    let files: serde_json::Map<String, serde_json::Value> =
        r.files.iter().map(|(name, p)| (name.clone(), path(p).into())).collect();
    let mut line = serde_json::json!({
        "index": r.index,
        "line": r.line,
        "scene": path(&r.scene),
        "camera": r.camera,
        "frame": r.frame,
        "time": r.time,
        "output": path(&r.output),
        "files": files,
        "status": status,
        "error": error,
        "notices": r.notices,
        "ms": {
            "load": micros(m.load), "upload": micros(m.upload), "gpu": micros(m.gpu), "readback": micros(m.readback),
            "render": micros(m.render), "encode": micros(m.encode), "write": micros(m.write)
        },
    });
    // The one number a reader needs to turn the depth PNG back into scene units.
    if let Some(scale) = r.depth_png16_scale {
        line["depth_png16_scale"] = scale.into();
    }
    // The camera the image was rendered through, null when it was not rendered.
    line["view"] = serde_json::to_value(&r.view).unwrap_or_default();
    line
}
