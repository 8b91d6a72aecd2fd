//! `--threads 1,2,4`: the same profile at each lavapipe thread count. lavapipe reads
//! LP_NUM_THREADS once, when its device is created, so each count runs in its own process: this
//! executable again, with the same flags and `--json -`, whose report the table is made from.

use super::{argv, table, write_json, Args};
use anyhow::Context as _;
use clap::CommandFactory as _;
use illume_lab::profile::ProfileReport;
use std::fmt::Write as _;

/// The profile's own flags that a child must not get: the thread list, and the outputs and what
/// they may replace (the parent writes them).
const PARENT_ONLY: [&str; 5] = ["threads", "json", "csv", "trace", "force"];

pub fn run(a: &Args, counts: &[usize]) -> anyhow::Result<()> {
    let matches = argv::profile_matches()?;
    let cli = crate::Cli::command();
    let profile = cli.find_subcommand("profile").expect("the profile subcommand");
    let flags = argv::tokens(profile, &matches, |id| !PARENT_ONLY.contains(&id));
    let exe = std::env::current_exe().context("cannot find this executable")?;
    let mut reports = Vec::new();
    for &n in counts {
        eprintln!("profile: LP_NUM_THREADS={n}");
        let out = std::process::Command::new(&exe)
            .arg("profile")
            .arg("--json=-")
            .args(&flags)
            .env("LP_NUM_THREADS", n.to_string())
            .output()
            .with_context(|| format!("cannot run {}", exe.display()))?;
        if !out.status.success() {
            let err = String::from_utf8_lossy(&out.stderr);
            let last = err.lines().rev().find(|l| !l.trim().is_empty()).unwrap_or("no message");
            anyhow::bail!("at LP_NUM_THREADS={n}: {}", last.trim_start_matches("illume: "));
        }
        let report: ProfileReport = serde_json::from_slice(&out.stdout)
            .with_context(|| format!("at LP_NUM_THREADS={n}: the child's report is not JSON"))?;
        reports.push((n, report));
    }
    let text = render(&reports);
    if super::table_to_stderr(a) {
        eprint!("{text}");
    } else {
        print!("{text}");
    }
    if let Some(path) = &a.json {
        #[derive(serde::Serialize)]
        struct AtThreads<'a> {
            lp_num_threads: usize,
            report: &'a ProfileReport,
        }
        let all: Vec<AtThreads> = reports.iter().map(|(n, report)| AtThreads { lp_num_threads: *n, report }).collect();
        write_json(a, path, &serde_json::json!({ "threads": all }))?;
    }
    Ok(())
}

/// One line per thread count: the frame's GPU span and host time, and each pass's median.
fn render(reports: &[(usize, ProfileReport)]) -> String {
    let mut out = String::new();
    let Some((_, first)) = reports.first() else { return out };
    let s = &first.scene;
    let _ = writeln!(
        out,
        "{} — {}×{}, {} triangles, {} lights, {}; first frame {}",
        s.scene,
        s.width,
        s.height,
        s.triangles,
        s.lights,
        first.device,
        table::frame_line(&first.first_frame)
    );
    let mut passes: Vec<&str> = Vec::new();
    for p in reports.iter().flat_map(|(_, r)| &r.passes) {
        if !passes.contains(&p.pass.as_str()) {
            passes.push(&p.pass);
        }
    }
    let _ = write!(out, "{:>8} {:>10} {:>20} {:>10} {:>8}", "threads", "GPU span", "95 % CI", "host", "frames");
    for p in &passes {
        let _ = write!(out, " {:>16}", p);
    }
    let _ = writeln!(out, "   (medians, ms)");
    for (n, r) in reports {
        let ci = r.frame_gpu_ms.median_ci95.map_or("—".into(), |[lo, hi]| format!("[{lo:.2}, {hi:.2}]"));
        let _ = write!(out, "{n:>8} {:>10.2} {ci:>20} {:>10.2} {:>8}", r.frame_gpu_ms.median, r.frame_host_ms.median, r.frames);
        for p in &passes {
            let cell = r.passes.iter().find(|x| x.pass == *p).map_or("—".into(), |x| format!("{:.3}", x.gpu_ms.median));
            let _ = write!(out, " {cell:>16}");
        }
        let _ = writeln!(out);
    }
    for (n, r) in reports {
        for note in &r.notes {
            let _ = writeln!(out, "note at {n} threads: {note}");
        }
    }
    out
}
