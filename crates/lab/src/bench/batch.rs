//! `illume bench batch`: images per second of `illume batch` against a loop of `illume render`
//! processes on the same jobs, with `--json` off and on, and whether the host work overlaps the
//! GPU's: the steady time per image (from when each image's JSON line arrives) against the median
//! render + encode time the same run reports per image. Peak RSS of each batch process (wait4) shows
//! whether memory stays flat as the job count grows. Everything runs as child processes of the
//! `illume` binary given, exactly as a user would run it.

use crate::stats::median;
use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Instant;

pub struct BatchBenchConfig {
    /// The `illume` binary to run.
    pub exe: PathBuf,
    /// Scenes the jobs cycle through.
    pub scenes: Vec<PathBuf>,
    pub jobs: usize,
    pub sizes: Vec<(u32, u32)>,
    /// Also run `illume batch` alone on this many jobs at the first size, for peak RSS.
    pub rss_jobs: Option<usize>,
    /// `--workers` of the batch runs.
    pub workers: usize,
}

/// One run: a way of rendering the jobs at one size.
#[derive(Clone, Debug, serde::Serialize)]
pub struct BatchRow {
    pub width: u32,
    pub height: u32,
    /// `batch`, `batch --json` or `render loop`.
    pub mode: String,
    pub images: usize,
    pub wall_s: f64,
    pub images_per_s: f64,
    /// Steady ms per image: the second half of the images' arrival times (batch --json only).
    pub steady_ms: Option<f64>,
    /// Medians of what the run reports per image (batch --json only): render_into on the host, and
    /// quantisation + encoding.
    pub render_ms: Option<f64>,
    pub encode_ms: Option<f64>,
    /// The child's peak resident set, MiB (batch runs).
    pub peak_rss_mib: Option<f64>,
}

/// Writes a manifest of `jobs` jobs cycling through `scenes` at `width` × `height` into `dir`.
fn manifest(dir: &Path, scenes: &[PathBuf], jobs: usize, width: u32, height: u32) -> std::io::Result<PathBuf> {
    let lines: Vec<String> = (0..jobs)
        .map(|j| {
            let scene = &scenes[j % scenes.len()];
            serde_json::json!({ "scene": scene, "output": format!("out/{j}.png"), "width": width, "height": height }).to_string()
        })
        .collect();
    let path = dir.join("jobs.jsonl");
    std::fs::write(&path, lines.join("\n"))?;
    Ok(path)
}

/// Runs `cmd` to its end, calling `line` with each line of its standard output as it arrives;
/// returns its exit status and peak RSS in MiB.
fn run_child(mut cmd: Command, mut line: impl FnMut(&str)) -> Result<(i32, f64), String> {
    let mut child = cmd.stdout(Stdio::piped()).stderr(Stdio::piped()).spawn().map_err(|e| format!("cannot run illume: {e}"))?;
    let stderr = child.stderr.take().expect("piped");
    let errors = std::thread::spawn(move || std::io::read_to_string(stderr).unwrap_or_default());
    for l in BufReader::new(child.stdout.take().expect("piped")).lines() {
        line(&l.map_err(|e| format!("reading illume's output: {e}"))?);
    }
    let (mut status, mut usage) = (0, unsafe { std::mem::zeroed::<libc::rusage>() });
    // SAFETY: the child is ours and not yet waited for (std's Child::wait is not called); `status`
    // and `usage` are valid for writes. wait4 reaps it, so std never waits for it again.
    let pid = unsafe { libc::wait4(child.id() as i32, &mut status, 0, &mut usage) };
    if pid < 0 {
        return Err(format!("waiting for illume: {}", std::io::Error::last_os_error()));
    }
    let code = if libc::WIFEXITED(status) { libc::WEXITSTATUS(status) } else { -1 };
    if code != 0 {
        return Err(format!("illume exited with {code}: {}", errors.join().unwrap_or_default().trim()));
    }
    // ru_maxrss is in KiB on Linux.
    Ok((code, usage.ru_maxrss as f64 / 1024.0))
}

/// One `illume batch` run of `jobs` jobs; with `json`, the steady time per image and the medians of
/// the reported phases.
fn batch_run(cfg: &BatchBenchConfig, jobs: usize, (width, height): (u32, u32), json: bool) -> Result<BatchRow, String> {
    let dir = tempfile::tempdir().map_err(|e| e.to_string())?;
    let manifest = manifest(dir.path(), &cfg.scenes, jobs, width, height).map_err(|e| e.to_string())?;
    let mut cmd = Command::new(&cfg.exe);
    cmd.arg("batch").arg(&manifest).arg("--workers").arg(cfg.workers.to_string());
    if json {
        cmd.arg("--json");
    }
    let (mut arrivals, mut render, mut encode) = (Vec::new(), Vec::new(), Vec::new());
    let start = Instant::now();
    let (_, rss) = run_child(cmd, |l| {
        let Ok(v) = serde_json::from_str::<serde_json::Value>(l) else { return };
        if v.get("index").is_none() {
            return;
        }
        arrivals.push(start.elapsed().as_secs_f64());
        let ms = |k: &str| v["ms"][k].as_f64().unwrap_or(f64::NAN);
        render.push(ms("render"));
        encode.push(ms("encode"));
    })?;
    let wall_s = start.elapsed().as_secs_f64();
    let steady_ms = (arrivals.len() >= 4).then(|| {
        let half = arrivals.len() / 2;
        (arrivals[arrivals.len() - 1] - arrivals[half - 1]) / (arrivals.len() - half) as f64 * 1e3
    });
    Ok(BatchRow {
        width,
        height,
        mode: if json { "batch --json" } else { "batch" }.into(),
        images: jobs,
        wall_s,
        images_per_s: jobs as f64 / wall_s,
        steady_ms,
        render_ms: json.then(|| median(render.iter().copied())),
        encode_ms: json.then(|| median(encode.iter().copied())),
        peak_rss_mib: Some(rss),
    })
}

/// The same jobs as one `illume render` process each, one after the other.
fn render_loop(cfg: &BatchBenchConfig, (width, height): (u32, u32)) -> Result<BatchRow, String> {
    let dir = tempfile::tempdir().map_err(|e| e.to_string())?;
    let start = Instant::now();
    for j in 0..cfg.jobs {
        let mut cmd = Command::new(&cfg.exe);
        cmd.arg("render").arg(&cfg.scenes[j % cfg.scenes.len()]).arg("-o").arg(dir.path().join(format!("{j}.png")));
        cmd.args(["--width", &width.to_string(), "--height", &height.to_string(), "--png-compression", "fast"]);
        run_child(cmd, |_| {})?;
    }
    let wall_s = start.elapsed().as_secs_f64();
    Ok(BatchRow {
        width,
        height,
        mode: "render loop".into(),
        images: cfg.jobs,
        wall_s,
        images_per_s: cfg.jobs as f64 / wall_s,
        steady_ms: None,
        render_ms: None,
        encode_ms: None,
        peak_rss_mib: None,
    })
}

/// Every row: per size, batch, batch --json and the render loop, interleaved in that order; then
/// the RSS runs.
pub fn measure(cfg: &BatchBenchConfig, mut progress: impl FnMut(&BatchRow)) -> Result<Vec<BatchRow>, String> {
    if cfg.scenes.is_empty() || cfg.jobs == 0 || cfg.sizes.is_empty() {
        return Err("the benchmark needs scenes, jobs and sizes".into());
    }
    let mut rows = Vec::new();
    let mut push = |row: BatchRow, rows: &mut Vec<BatchRow>| {
        progress(&row);
        rows.push(row);
    };
    for &size in &cfg.sizes {
        push(batch_run(cfg, cfg.jobs, size, false)?, &mut rows);
        push(batch_run(cfg, cfg.jobs, size, true)?, &mut rows);
        push(render_loop(cfg, size)?, &mut rows);
    }
    if let Some(n) = cfg.rss_jobs {
        push(batch_run(cfg, n, cfg.sizes[0], true)?, &mut rows);
    }
    Ok(rows)
}
