//! The A/B comparisons: two option sets in one process (`--compare`), two builds in lock-step
//! processes (`--compare-binary`, with `--serve` the child's side), two saved reports
//! (`--compare-json`).

use super::{argv, csv_frames, load, shading_name, table, trace_frames, write_json, Args, Loaded};
use crate::cli::DeviceArgs;
use anyhow::Context as _;
use clap::{Args as _, Command};
use illume::camera::View;
use illume::{FrameTargets, GpuScene};
use illume_lab::profile::compare::{self, alternate, Comparison};
use illume_lab::profile::serve::{self, Hello, Server, PROTOCOL};
use illume_lab::profile::{FrameCounts, FrameSample, FrameSetup, Frames, OptionsReport, ProfileReport, BUILD_COMMIT};
use illume_lab::trace::{FrameTracks, Trace};
use std::ffi::OsString;
use std::path::Path;
use std::time::Instant;

/// One side of a paired comparison, as saved in the JSON.
#[derive(serde::Serialize)]
struct SideReport<'a> {
    /// The option string as given, and the scene flags it came to.
    given: &'a str,
    flags: Vec<String>,
    options: Option<OptionsReport>,
    commit: String,
    first_frame: &'a FrameSample,
    warmup_frames: usize,
    samples: &'a [FrameSample],
}

#[derive(serde::Serialize)]
struct ComparisonReport<'a> {
    device: String,
    comparison: &'a Comparison,
    a: SideReport<'a>,
    b: SideReport<'a>,
}

impl<'a> SideReport<'a> {
    fn new(given: &'a str, flags: Vec<String>, options: Option<OptionsReport>, commit: String, f: &'a Frames) -> Self {
        SideReport { given, flags, options, commit, first_frame: &f.first, warmup_frames: f.warmup.len(), samples: &f.measured }
    }
}

fn flags(tokens: &[OsString]) -> Vec<String> {
    tokens.iter().map(|t| t.to_string_lossy().into_owned()).collect()
}

/// Prints the comparison, then writes what was asked for.
fn finish(
    a: &Args,
    text: String,
    report: &impl serde::Serialize,
    sides: [(&str, &Frames); 2],
    trace: Option<Trace>,
) -> anyhow::Result<()> {
    if super::table_to_stderr(a) {
        eprint!("{text}");
    } else {
        print!("{text}");
    }
    if let Some(path) = &a.json {
        write_json(a, path, report)?;
    }
    if let Some(path) = &a.csv {
        let rows: Vec<_> = sides.iter().flat_map(|(side, f)| csv_frames(side, f)).collect();
        a.with_policy(path, |policy| illume_lab::profile::write_csv(path, &rows, policy))?;
    }
    if let (Some(path), Some(t)) = (&a.trace, trace) {
        a.with_policy(path, |policy| t.write(path, policy))?;
    }
    Ok(())
}

fn new_trace(a: &Args, origin: Instant, process: &str) -> Option<(Trace, [FrameTracks; 2])> {
    a.trace.as_ref().map(|_| {
        let mut t = Trace::starting_at(origin);
        t.name_process(process);
        let tracks = [t.frame_tracks("A"), t.frame_tracks("B")];
        (t, tracks)
    })
}

/// `--compare A B`: both sides on one context, sharing the scene's buffers where they load the
/// same file and the frame targets where size and G-buffer layout agree.
pub fn in_process(a: &Args, counts: FrameCounts, x: &str, y: &str) -> anyhow::Result<()> {
    let matches = argv::profile_matches()?;
    let (sa, tokens_a) = argv::side("A", x, &matches)?;
    let (sb, tokens_b) = argv::side("B", y, &matches)?;
    let origin = Instant::now();
    let mut trace = new_trace(a, origin, "illume profile --compare");
    let (ctx, la) = load(&sa, &a.device, trace.as_mut().map(|(t, [tracks, _])| (t, *tracks)))?;
    let options_b = sb.options()?;
    // B's scene: A's when both name the same file; its own otherwise.
    let own_scene = if sb.scene != sa.scene { Some(sb.load()?) } else { None };
    let view_b = match &own_scene {
        Some((_, view)) => view.clone(),
        None => View::new(&illume::choose_camera(&la.scene, sb.render.camera.as_deref())?, sb.render.width, sb.render.height),
    };
    let own_gpu = own_scene.as_ref().map(|(s, _)| GpuScene::new(&ctx, s)).transpose()?;
    let (scene_b, gpu_b) = match (&own_scene, &own_gpu) {
        (Some((s, _)), Some(g)) => (s, g),
        _ => (&la.scene, &la.gpu),
    };
    let same_targets = (view_b.width, view_b.height, options_b.layout) == (la.view.width, la.view.height, la.options.layout);
    let own_targets =
        (!same_targets).then(|| FrameTargets::new(&ctx, view_b.width, view_b.height, options_b.layout)).transpose()?;
    let setup_a = la.setup();
    let setup_b = FrameSetup {
        scene: scene_b,
        gpu: gpu_b,
        view: &view_b,
        options: &options_b,
        targets: own_targets.as_ref().unwrap_or(&la.targets),
    };

    let frames_origin = Instant::now();
    let (first_a, out_a) = setup_a.render(&ctx, frames_origin)?;
    let (first_b, out_b) = setup_b.render(&ctx, frames_origin)?;
    let one = |s: &FrameSetup| s.render(&ctx, frames_origin).map(|(sample, _)| sample);
    let (warm_a, warm_b) = alternate(|n| n < counts.warmup as usize, || one(&setup_a), || one(&setup_b))?;
    let start = Instant::now();
    let (ma, mb) = alternate(|n| counts.more(n, start.elapsed()), || one(&setup_a), || one(&setup_b))?;

    let label = |given: &str, tokens: &[OsString]| {
        let given = if given.is_empty() { "\"\"".to_string() } else { given.to_string() };
        let flags = flags(tokens);
        format!("{given} → {}", if flags.is_empty() { "the defaults".to_string() } else { flags.join(" ") })
    };
    let comparison = compare::paired((&label(x, &tokens_a), &ma), (&label(y, &tokens_b), &mb));
    let fa = Frames { first: first_a, warmup: warm_a, measured: ma, plan: out_a.plan };
    let fb = Frames { first: first_b, warmup: warm_b, measured: mb, plan: out_b.plan };
    let oa = OptionsReport::new(shading_name(sa.render.shading), &la.options, &fa.plan);
    let ob = OptionsReport::new(shading_name(sb.render.shading), &options_b, &fb.plan);
    let how = format!(
        "one process, one context on {}; scene {}; frame targets {}",
        ctx.device.info.name,
        if own_scene.is_some() { "loaded per side" } else { "shared" },
        if same_targets { "shared" } else { "per side" }
    );
    let mut text = table::comparison(&comparison, &how);
    for (side, o) in [("A", &oa), ("B", &ob)] {
        text += &format!(
            "{side} used: shading {}, light loop {}, culling {}\n",
            o.shading,
            o.light_loop.as_deref().unwrap_or("none"),
            o.culling_used
        );
    }
    let report = ComparisonReport {
        device: ctx.device.info.name.clone(),
        comparison: &comparison,
        a: SideReport::new(x, flags(&tokens_a), Some(oa), BUILD_COMMIT.into(), &fa),
        b: SideReport::new(y, flags(&tokens_b), Some(ob), BUILD_COMMIT.into(), &fb),
    };
    let trace = trace.map(|(mut t, [ta, tb])| {
        let o = t.us(frames_origin);
        trace_frames(&mut t, ta, o, &fa);
        trace_frames(&mut t, tb, o, &fb);
        t
    });
    finish(a, text, &report, [("A", &fa), ("B", &fb)], trace)
}

/// The device and scene flags this profile was given, for a `--serve` child.
fn serve_args(a: &Args, matches: &clap::ArgMatches) -> Vec<OsString> {
    let device = DeviceArgs::augment_args(Command::new("device"));
    let mut args: Vec<OsString> = vec!["profile".into(), "--serve".into(), format!("--warmup={}", a.warmup).into()];
    args.extend(argv::tokens(&device, matches, |_| true));
    args.extend(argv::scene_tokens(matches));
    args
}

/// `--compare-binary OTHER`: this build and OTHER, each serving frames in its own process; the
/// parent asks them in turn, so only one renders at a time.
pub fn two_builds(a: &Args, counts: FrameCounts, other: &Path) -> anyhow::Result<()> {
    anyhow::ensure!(other.is_file(), "--compare-binary {}: no such file", other.display());
    let matches = argv::profile_matches()?;
    let args = serve_args(a, &matches);
    let this = std::env::current_exe().context("cannot find this build's executable")?;
    let origin = Instant::now();
    let spawn = |exe: &Path| {
        let mut c = std::process::Command::new(exe);
        c.args(&args);
        Server::spawn(&exe.display().to_string(), c).map_err(anyhow::Error::msg)
    };
    let mut sa = spawn(&this)?;
    let mut sb = spawn(other)?;
    let frames_origin = Instant::now();
    let (mut starts_a, mut starts_b) = (Vec::new(), Vec::new());
    let start = Instant::now();
    let (ma, mb) = alternate(
        |n| counts.more(n, start.elapsed()),
        || ask(&mut sa, &mut starts_a, frames_origin),
        || ask(&mut sb, &mut starts_b, frames_origin),
    )?;
    let (ha, hb) = (sa.hello.clone(), sb.hello.clone());
    sa.quit().map_err(anyhow::Error::msg)?;
    sb.quit().map_err(anyhow::Error::msg)?;
    let label = |exe: &Path, h: &Hello| format!("{} (build {}, {})", exe.display(), h.commit, h.device);
    let (la, lb) = (label(&this, &ha), label(other, &hb));
    let comparison = compare::paired((&la, &ma), (&lb, &mb));
    let how = format!("two processes in lock-step (profile protocol {PROTOCOL}), one rendering at a time");
    let text = table::comparison(&comparison, &how);
    // The parent's clock places the children's frames: each began when it was asked for.
    let with_starts = |mut v: Vec<FrameSample>, starts: &[f64]| {
        v.iter_mut().zip(starts).for_each(|(f, &t)| f.at_ms = t);
        v
    };
    let plan = illume::renderer::FramePlan { methods: Vec::new(), lighting: None, ..Default::default() };
    let fa =
        Frames { first: ha.first_frame.clone(), warmup: Vec::new(), measured: with_starts(ma, &starts_a), plan: plan.clone() };
    let fb = Frames { first: hb.first_frame.clone(), warmup: Vec::new(), measured: with_starts(mb, &starts_b), plan };
    let (ea, eb) = (this.display().to_string(), other.display().to_string());
    let [ra, rb] = [(&ea, &ha, &fa), (&eb, &hb, &fb)].map(|(exe, h, f)| {
        let mut s = SideReport::new(exe, flags(&args), None, h.commit.clone(), f);
        s.warmup_frames = a.warmup as usize;
        s
    });
    let report = ComparisonReport { device: ha.device.clone(), comparison: &comparison, a: ra, b: rb };
    let trace = new_trace(a, origin, "illume profile --compare-binary").map(|(mut t, [ta, tb])| {
        let o = t.us(frames_origin);
        // The first frames were rendered before the hellos: only the measured ones are placed.
        for (tracks, f) in [(ta, &fa), (tb, &fb)] {
            for (i, s) in f.measured.iter().enumerate() {
                t.frame(tracks, &format!("measured frame {i}"), o + s.at_ms * 1e3, s);
            }
        }
        t
    });
    finish(a, text, &report, [("A", &fa), ("B", &fb)], trace)
}

/// One frame from `server`; its request time (ms after `origin`) goes to `starts`.
fn ask(server: &mut Server, starts: &mut Vec<f64>, origin: Instant) -> anyhow::Result<FrameSample> {
    let t = Instant::now();
    let f = server.frame().map_err(anyhow::Error::msg)?;
    starts.push((t - origin).as_secs_f64() * 1e3);
    Ok(f)
}

/// `--serve`: the child's side of the lock-step protocol.
pub fn serve(a: &Args, counts: FrameCounts) -> anyhow::Result<()> {
    let setup = || -> anyhow::Result<(illume::Context, Loaded)> { load(&a.scene, &a.device, None) };
    let stdout = std::io::stdout();
    let (ctx, loaded) = match setup() {
        Ok(v) => v,
        Err(e) => {
            let line = serde_json::to_string(&serve::Message::Error(format!("{e:#}").replace('\n', " ")))?;
            println!("{line}");
            return Err(e);
        }
    };
    let origin = Instant::now();
    let frame = loaded.setup();
    let first = frame.render(&ctx, origin)?.0;
    for _ in 0..counts.warmup {
        frame.render(&ctx, origin)?;
    }
    let hello =
        Hello { protocol: PROTOCOL, commit: BUILD_COMMIT.into(), device: ctx.device.info.name.clone(), first_frame: first };
    serve::serve(std::io::stdin().lock(), stdout.lock(), hello, || {
        frame.render(&ctx, origin).map(|(s, _)| s).map_err(|e| e.to_string())
    })
    .map_err(anyhow::Error::msg)
}

/// `--compare-json A B`: two saved reports, unpaired.
pub fn saved(a: &Args, x: &Path, y: &Path) -> anyhow::Result<()> {
    let read = |p: &Path| -> anyhow::Result<ProfileReport> {
        let text = std::fs::read_to_string(p).with_context(|| format!("{}: cannot read", p.display()))?;
        serde_json::from_str(&text).map_err(|e| anyhow::anyhow!("{}: not an `illume profile --json` report ({e})", p.display()))
    };
    let (ra, rb) = (read(x)?, read(y)?);
    let label = |p: &Path, r: &ProfileReport| {
        format!(
            "{} ({}, {}×{}, shading {}, build {}, {})",
            p.display(),
            r.scene.scene,
            r.scene.width,
            r.scene.height,
            r.options.shading,
            r.commit,
            r.device
        )
    };
    let comparison = compare::unpaired((&label(x, &ra), &ra.samples), (&label(y, &rb), &rb.samples));
    let mut text = table::comparison(&comparison, "saved runs");
    if ra.scene != rb.scene || ra.device != rb.device {
        text += "note: the two runs differ in scene, size or device\n";
    }
    if super::table_to_stderr(a) {
        eprint!("{text}");
    } else {
        print!("{text}");
    }
    if let Some(path) = &a.json {
        write_json(a, path, &comparison)?;
    }
    Ok(())
}
