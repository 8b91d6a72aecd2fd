//! Rendering a batch on one [`Context`]: pipelines are made once, each scene is loaded and uploaded
//! once while its images render (at most [`RunOptions::resident_scenes`] at a time), and the host
//! work overlaps the GPU's — while frame i+1 renders on this thread, frame i is quantised, encoded
//! and written on worker threads, with at most [`RunOptions::workers`] frames waiting for them, and
//! the next scene the images need is loaded on a thread of its own (uploaded when its turn comes:
//! the device is this thread's).
//!
//! A failing image fails alone (a scene that does not load, a camera it lacks, an output that cannot
//! be written) and the run goes on; a device failure stops the run after the workers have finished
//! the images they hold, so that every image at an output path is complete.

use super::expand::{AovFile, CameraPick, Image};
use super::manifest::Job;
use super::shard::Shard;
use crate::aov::{self, Layer};
use crate::camera::{look_at, orbit_camera, random_camera, View, ViewMetadata};
use crate::error::{Error, Result};
use crate::options::{GBufferRead, Named, RenderOptions, SideLimit};
use crate::output::{self, ExrCompression, PngCompression, Replace, Transfer, WriteOptions};
use crate::resources::{FrameTargets, GpuScene};
use crate::scene::{LoadOptions, Scene, SceneTime};
use crate::Context;
use crate::RenderOutput;
use glam::DVec3;
use std::path::PathBuf;
use std::sync::mpsc;
use std::time::Instant;

#[derive(Clone, Debug)]
pub struct RunOptions {
    /// Skip images whose output is already a complete image (resuming a killed run).
    pub skip_existing: bool,
    pub replace: Replace,
    pub png: PngCompression,
    /// Encode-and-write threads (at most one per hardware thread); also the most finished frames
    /// waiting for one.
    pub workers: usize,
    /// Scenes kept loaded and uploaded at once.
    pub resident_scenes: usize,
    pub load: LoadOptions,
    /// Files no image may replace besides each job's scene: the manifest the jobs came from.
    pub protected: Vec<PathBuf>,
    /// The host memory, in bytes, one image with AOVs may take ([`aov::host_bytes`], checked before
    /// its frame renders: above it the image fails with class memory); an image that fits alone but
    /// not beside the frames still held for the workers ([`aov::held_bytes`]) waits for them to be
    /// written first. None: not checked.
    pub host_memory: Option<u64>,
}

impl RunOptions {
    /// The encode-and-write threads a run starts: `workers`, at least one and at most one per
    /// hardware thread (more only take memory: each holds a frame).
    pub fn worker_threads(&self) -> usize {
        self.workers.clamp(1, std::thread::available_parallelism().map_or(1, |n| n.get()))
    }
}

impl Default for RunOptions {
    fn default() -> Self {
        RunOptions {
            skip_existing: false,
            replace: Replace::Writable,
            png: PngCompression::Fast,
            workers: 2,
            resident_scenes: 2,
            load: LoadOptions::default(),
            protected: Vec::new(),
            host_memory: None,
        }
    }
}

/// What became of one image.
#[derive(Clone, Debug, PartialEq)]
pub enum Status {
    Ok,
    /// `--skip-existing` found a complete image at its output.
    Skipped,
    Failed {
        class: ErrorClass,
        message: String,
    },
}

/// What kind of failure, for a batch: whether the image fails alone or the run stops. Finer than
/// [`crate::error::ErrorClass`] where a batch user acts differently (a scene to fix vs a job's
/// option), coarser where nothing but stopping is safe.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ErrorClass {
    /// The scene did not load or is invalid.
    Scene,
    /// The job asked for something the scene or the device cannot give (a camera, a size, a
    /// feature the device lacks).
    Options,
    /// The image's memory could not be had (too large for the device): it fails alone.
    Memory,
    /// The image could not be written.
    Output,
    /// The device was lost or hung, or failed in a way illume cannot place: the run stops.
    Device,
    /// illume itself failed (a panic: a bug) on this image: it fails alone.
    Internal,
}

impl ErrorClass {
    pub fn of(e: &Error) -> Self {
        use crate::error::ErrorClass as C;
        match (e.class(), e) {
            (C::Input, Error::Scene { .. } | Error::InvalidScene(_)) => ErrorClass::Scene,
            (C::Input | C::Unsupported, _) => ErrorClass::Options,
            (C::OutOfMemory, _) => ErrorClass::Memory,
            (C::Output, _) => ErrorClass::Output,
            (C::DeviceLost | C::Internal, _) => ErrorClass::Device,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            ErrorClass::Scene => "scene",
            ErrorClass::Options => "options",
            ErrorClass::Memory => "memory",
            ErrorClass::Output => "output",
            ErrorClass::Device => "device",
            ErrorClass::Internal => "internal",
        }
    }
}

/// Milliseconds spent on one image, per phase (0 for a phase it did not need: a scene already
/// loaded, a skipped image).
#[derive(Clone, Debug, Default)]
pub struct Phases {
    /// Reading and checking the scene (on the look-ahead thread when it was loaded ahead).
    pub load: f64,
    pub upload: f64,
    /// The GPU passes (their timestamps), the readback copies apart.
    pub gpu: f64,
    /// The readback pass's copies (its timestamp).
    pub readback: f64,
    /// `render_into` on the host: recording, submitting, waiting and reading back.
    pub render: f64,
    /// Quantisation and image encoding.
    pub encode: f64,
    pub write: f64,
    /// When each phase ran and on which thread (for a trace of the run).
    pub spans: Spans,
}

/// When one image's phases ran.
#[derive(Clone, Debug, Default)]
pub struct Spans {
    /// Loading its scene: start, end, and whether it was loaded ahead on the look-ahead thread
    /// (else on the render thread). None when the scene was resident.
    pub load: Option<(Instant, Instant, bool)>,
    pub upload: Option<(Instant, Instant)>,
    /// Its frames (the image's, then an AOV frame of its own): start and end of `render_into`, the
    /// GPU passes (start times within the frame) and the host's phases.
    pub frames: Vec<FrameSpan>,
    /// Encoding and writing each file, on worker `usize`.
    pub encode: Vec<(usize, Instant, Instant)>,
    pub write: Vec<(usize, Instant, Instant)>,
}

#[derive(Clone, Debug)]
pub struct FrameSpan {
    pub start: Instant,
    pub end: Instant,
    pub passes: Vec<crate::vulkan::query::PassStats>,
    pub host: crate::renderer::HostPhases,
}

/// One image's outcome, as the run reports it.
#[derive(Clone, Debug)]
pub struct ImageReport {
    /// The image's index in the expanded manifest.
    pub index: usize,
    /// The manifest line of its job.
    pub line: usize,
    pub scene: PathBuf,
    pub camera: String,
    /// Its frame number and time, for a job with `frames` (the time alone for one with `time`).
    pub frame: Option<usize>,
    pub time: Option<f64>,
    pub output: PathBuf,
    pub status: Status,
    pub ms: Phases,
    /// What the user should know about this image (the scene had no lights: the default rig), on
    /// the first image of its scene the run renders only.
    pub notices: Vec<String>,
    /// Every file it writes, by name ([`Image::named_files`]).
    pub files: Vec<(String, PathBuf)>,
    /// The scale of its 16-bit depth PNG (value = round(depth × scale)), when it writes one.
    pub depth_png16_scale: Option<f64>,
    /// The camera it was rendered through (None when it was not rendered: skipped, or failed
    /// before its view was made).
    pub view: Option<ViewMetadata>,
}

/// What the run did, in sum.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Summary {
    pub ok: usize,
    pub skipped: usize,
    pub failed: usize,
    /// The device failed and the run stopped early.
    pub device_failed: bool,
}

/// A loaded and uploaded scene.
struct Resident {
    key: SceneKey,
    /// The scene, or why it failed to load (each of its images reports that, without loading again).
    loaded: std::result::Result<(Scene, GpuScene), (ErrorClass, String)>,
}

/// A finished frame on its way to a worker.
struct Work {
    report: ImageReport,
    width: u32,
    height: u32,
    pixels: Vec<[f32; 4]>,
    /// The AOV layers, and the files they go to.
    layers: Vec<Layer>,
    aov_files: Vec<AovFile>,
    /// Where the view goes as JSON, when the job asks.
    camera_json: Option<PathBuf>,
    transfer: Transfer,
    exposure: f64,
    exr: ExrCompression,
    /// The files none of its outputs may replace (its scene, the manifest), checked again at write time.
    inputs: Vec<PathBuf>,
}

/// Renders `images` of `jobs` that `shard` takes, reporting each as it finishes (in the order the
/// workers finish them).
pub fn run(
    ctx: &Context,
    jobs: &[Job],
    images: &[Image],
    shard: Shard,
    options: &RunOptions,
    report: &mut dyn FnMut(&ImageReport),
) -> Result<Summary> {
    let mut summary = Summary::default();
    let count = |r: &ImageReport, summary: &mut Summary| match r.status {
        Status::Ok => summary.ok += 1,
        Status::Skipped => summary.skipped += 1,
        Status::Failed { .. } => summary.failed += 1,
    };
    let workers = options.worker_threads();
    let (work_tx, work_rx) = mpsc::sync_channel::<Work>(workers);
    let work_rx = std::sync::Mutex::new(work_rx);
    let (done_tx, done_rx) = mpsc::channel::<ImageReport>();
    let write_options = WriteOptions { replace: options.replace, inputs: &[], png: options.png, ..Default::default() };
    std::thread::scope(|scope| {
        for worker in 0..workers {
            let (rx, done) = (&work_rx, done_tx.clone());
            scope.spawn(move || loop {
                let next = rx.lock().unwrap_or_else(|e| e.into_inner()).recv();
                let Ok(work) = next else { break };
                let report = work.report.clone();
                let written =
                    std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| encode_and_write(work, &write_options, worker)));
                let _ = done.send(written.unwrap_or_else(|panic| ImageReport {
                    status: Status::Failed { class: ErrorClass::Internal, message: internal_error(&*panic) },
                    ..report
                }));
            });
        }
        drop(done_tx);
        let mut held = Held { scenes: Vec::new(), targets: Vec::new(), prefetch: None };
        // The host memory each finished frame still holds until a worker has written it (by image).
        let mut in_flight: std::collections::HashMap<usize, u64> = std::collections::HashMap::new();
        // The notices already given, by scene: each is said once per scene, not on every image.
        let mut told: std::collections::HashSet<(PathBuf, String)> = std::collections::HashSet::new();
        // This shard's images, each with whether it is skipped: its files are checked once, here,
        // not again by every look-ahead that passes over it.
        let mine: Vec<(&Image, bool)> = images
            .iter()
            .filter(|i| shard.takes(i.index))
            .map(|i| {
                let job = &jobs[i.job];
                // A camera JSON is renamed into place whole with the image's other files: it is
                // complete when it is there.
                let complete = |f: &std::path::Path| {
                    if i.camera_json.as_deref() == Some(f) {
                        f.is_file()
                    } else {
                        output::is_complete_of_size(f, job.width, job.height)
                    }
                };
                (i, options.skip_existing && i.files().all(complete))
            })
            .collect();
        for (k, &(image, skipped)) in mine.iter().enumerate() {
            let job = &jobs[image.job];
            if held.prefetch.is_none() {
                held.prefetch = next_scene(jobs, &mine[k + 1..], &SceneKey::of(jobs, image), &held.scenes)
                    .map(|key| Prefetch::start(key, &options.load));
            }
            let mut r = ImageReport {
                index: image.index,
                line: job.line,
                scene: job.scene.clone(),
                camera: image.camera_label.clone(),
                frame: image.frame,
                time: image.time,
                output: image.output.clone(),
                status: Status::Ok,
                ms: Phases::default(),
                notices: Vec::new(),
                files: image.named_files().into_iter().map(|(name, path)| (name, path.to_path_buf())).collect(),
                depth_png16_scale: job.depth_png16,
                view: None,
            };
            if skipped {
                r.status = Status::Skipped;
            } else {
                // Frames waiting for a worker hold memory too: an image with AOVs that would not fit
                // beside them waits until the workers have written them (then it is checked alone).
                if let Some(budget) = options.host_memory.filter(|_| !job.aovs.is_empty()) {
                    let need = aov::host_bytes(job.width, job.height, &job.aovs);
                    while !in_flight.is_empty() && need.saturating_add(in_flight.values().sum()) > budget {
                        let Ok(done) = done_rx.recv() else { break };
                        in_flight.remove(&done.index);
                        count(&done, &mut summary);
                        report(&done);
                    }
                }
                // A panic (a bug) fails this image alone: what it held is dropped, the run goes on.
                let rendered = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                    render(ctx, job, image, options, &mut held, &mut r.ms)
                }))
                .unwrap_or_else(|panic| Err(Failure::Known((ErrorClass::Internal, internal_error(&*panic)))));
                match rendered {
                    Ok(Rendered { pixels, layers, notices, view }) => {
                        // Said with the first image of its scene this run renders (the render
                        // thread's order is the index order, whichever worker finishes first).
                        r.notices = notices.into_iter().filter(|n| told.insert((job.scene.clone(), n.clone()))).collect();
                        r.view = Some(view.metadata());
                        let work = Work {
                            report: r,
                            width: job.width,
                            height: job.height,
                            pixels,
                            layers,
                            aov_files: image.aov_files.clone(),
                            camera_json: image.camera_json.clone(),
                            transfer: job.transfer,
                            exposure: job.overrides.exposure,
                            exr: job.exr_compression,
                            inputs: std::iter::once(&job.scene).chain(&options.protected).cloned().collect(),
                        };
                        in_flight.insert(image.index, aov::held_bytes(job.width, job.height, &job.aovs));
                        // Blocks while every worker is busy and the queue is full: bounded memory.
                        if work_tx.send(work).is_err() {
                            break;
                        }
                        while let Ok(done) = done_rx.try_recv() {
                            in_flight.remove(&done.index);
                            count(&done, &mut summary);
                            report(&done);
                        }
                        continue;
                    }
                    Err(e) => {
                        let (class, message) = match e {
                            Failure::New(e) => (ErrorClass::of(&e), e.to_string()),
                            Failure::Known(known) => known,
                        };
                        r.status = Status::Failed { class, message: crate::scene::printable(&message).into_owned() };
                        if class == ErrorClass::Device {
                            summary.device_failed = true;
                        }
                    }
                }
            }
            count(&r, &mut summary);
            report(&r);
            if summary.device_failed {
                break;
            }
        }
        // A scene loaded ahead for images the run did not reach (it stopped early).
        if let Some(p) = held.prefetch.take() {
            let _ = p.finish();
        }
        drop(work_tx);
        for done in done_rx.iter() {
            count(&done, &mut summary);
            report(&done);
        }
    });
    Ok(summary)
}

/// The one-line message of an image whose rendering panicked (its class, [`ErrorClass::Internal`],
/// says "internal error"): the panic's message, made printable.
fn internal_error(panic: &(dyn std::any::Any + Send)) -> String {
    let what = panic.downcast_ref::<&str>().copied().or_else(|| panic.downcast_ref::<String>().map(String::as_str));
    let what = what.unwrap_or("a panic without a message").replace('\n', " ");
    crate::scene::printable(&what).into_owned()
}

/// What the run keeps between images: resident scenes (least recently used first), frame targets
/// per size, the scene loading ahead.
struct Held {
    scenes: Vec<Resident>,
    targets: Vec<FrameTargets>,
    prefetch: Option<Prefetch>,
}

/// One image's frame: the lit pixels, its AOV layers, the notices for the user.
struct Rendered {
    pixels: Vec<[f32; 4]>,
    layers: Vec<Layer>,
    notices: Vec<String>,
    /// The view it was rendered through (after the job's overrides).
    view: View,
}

/// A scene as loaded: its file at a time of its animations (each time is its own scene: the
/// loader poses nodes, skins and morph targets).
#[derive(Clone, Debug, PartialEq)]
struct SceneKey {
    path: PathBuf,
    time: SceneTime,
}

impl SceneKey {
    fn of(jobs: &[Job], image: &Image) -> Self {
        Self::new(&jobs[image.job], image)
    }

    fn new(job: &Job, image: &Image) -> Self {
        SceneKey { path: job.scene.clone(), time: SceneTime { time: image.time, animation: job.animation.clone() } }
    }

    /// The run's load options at this key's time.
    fn options(&self, load: &LoadOptions) -> LoadOptions {
        LoadOptions { time: self.time.clone(), ..load.clone() }
    }

    fn load(&self, load: &LoadOptions) -> Result<Scene> {
        crate::scene::load_with(&self.path, &self.options(load))
    }
}

/// A scene loading on its own thread while the current one renders.
struct Prefetch {
    key: SceneKey,
    thread: std::thread::JoinHandle<(Result<Scene>, Instant, Instant)>,
}

impl Prefetch {
    fn start(key: SceneKey, options: &LoadOptions) -> Self {
        let (k, options) = (key.clone(), options.clone());
        let thread = std::thread::spawn(move || {
            let start = Instant::now();
            let scene = k.load(&options);
            (scene, start, Instant::now())
        });
        Prefetch { key, thread }
    }

    /// The loaded scene and when its loading ran (on its thread).
    fn finish(self) -> (Result<Scene>, Instant, Instant) {
        let now = Instant::now();
        self.thread.join().unwrap_or_else(|_| (Err(Error::Options("loading the scene panicked".into())), now, now))
    }
}

/// The scene the next images (a bounded look-ahead) need that is neither `current` nor resident.
fn next_scene(jobs: &[Job], next: &[(&Image, bool)], current: &SceneKey, scenes: &[Resident]) -> Option<SceneKey> {
    next.iter()
        .take(64)
        .filter(|(_, skipped)| !skipped)
        .map(|(i, _)| SceneKey::of(jobs, i))
        .find(|k| k != current && !scenes.iter().any(|r| &r.key == k))
}

/// Why an image failed: an error now, or a scene's load failure met again.
enum Failure {
    New(Error),
    Known((ErrorClass, String)),
}

impl From<Error> for Failure {
    fn from(e: Error) -> Self {
        Failure::New(e)
    }
}

/// Renders one image: its scene loaded and uploaded if it is not resident, the view made from its
/// camera, the frame rendered into targets of its size — and its AOVs, from the same frame when its
/// options give them, else from a second frame through the G-buffer.
fn render(
    ctx: &Context,
    job: &Job,
    image: &Image,
    options: &RunOptions,
    held: &mut Held,
    ms: &mut Phases,
) -> std::result::Result<Rendered, Failure> {
    let Held { scenes, targets, prefetch } = held;
    let inputs: Vec<&std::path::Path> =
        std::iter::once(job.scene.as_path()).chain(options.protected.iter().map(PathBuf::as_path)).collect();
    // The output's format from its extension; the AOV files' formats are the manifest's.
    let write = WriteOptions { replace: options.replace, inputs: &inputs, ..Default::default() };
    output::check_target(&image.output, &write)?;
    for path in image.files().skip(1) {
        output::check_path(path, &write.policy())?;
    }
    if let Some(budget) = options.host_memory.filter(|_| !job.aovs.is_empty()) {
        let need = aov::host_bytes(job.width, job.height, &job.aovs);
        if need > budget {
            let what = format!("a {}×{} image with {} AOVs (its frame, layers and EXR)", job.width, job.height, job.aovs.len());
            return Err(Error::OutOfMemory {
                what,
                bytes: need,
                heap: None,
                shortage: crate::error::Shortage::HostBudget(budget),
            }
            .into());
        }
    }
    let key = SceneKey::new(job, image);
    let resident = match scenes.iter().position(|s| s.key == key) {
        Some(i) => scenes.remove(i),
        None => {
            if scenes.len() >= options.resident_scenes.max(1) {
                scenes.remove(0);
            }
            let scene = match prefetch.take_if(|p| p.key == key) {
                Some(p) => {
                    let (scene, start, end) = p.finish();
                    ms.load = (end - start).as_secs_f64() * 1e3;
                    ms.spans.load = Some((start, end, true));
                    scene
                }
                None => {
                    let start = Instant::now();
                    let scene = key.load(&options.load);
                    ms.load = start.elapsed().as_secs_f64() * 1e3;
                    ms.spans.load = Some((start, Instant::now(), false));
                    scene
                }
            };
            let loaded = scene.and_then(|scene| upload(ctx, scene, ms)).map_err(|e| (ErrorClass::of(&e), e.to_string()));
            Resident { key, loaded }
        }
    };
    // The most recently used scene is last; the least recently used goes first when room is needed.
    scenes.push(resident);
    let (scene, gpu) = match &mut scenes.last_mut().expect("just pushed").loaded {
        Ok((scene, gpu)) => (scene, &*gpu),
        Err(failure) => return Err(Failure::Known(failure.clone())),
    };
    let camera = match &image.camera {
        CameraPick::Default => crate::choose_camera(scene, None)?,
        CameraPick::Index(i) => crate::choose_camera(scene, Some(&i.to_string()))?,
        CameraPick::Name(n) => crate::choose_camera(scene, Some(n))?,
        CameraPick::Pose { eye, target, up, yfov } => {
            let (eye, target) = (DVec3::from(*eye), DVec3::from(*target));
            look_at(eye, target, DVec3::from(*up), *yfov, (eye - target).length() * 1e-3)
        }
        CameraPick::Orbit { k, count, elevation } => orbit_camera(scene, *k, *count, *elevation),
        CameraPick::Random { k, poses } => random_camera(scene, poses, *k),
    };
    // render_into checks the view's range (after the overrides); the size is checked here, before
    // targets of that size are made.
    let view = View::new(&camera, job.width, job.height);
    crate::options::check_size(view.width, view.height, SideLimit::Device(ctx.device.info.max_image_dimension_2d))?;
    // The job's lights, ambient and background, in place for this image and put back after it (the
    // geometry is not copied).
    let kept = (scene.lights.clone(), scene.ambient, scene.background);
    let rendered = job.overrides.apply_in_place(scene, view).and_then(|(view, overrides)| {
        let (pixels, layers) = frames(ctx, scene, gpu, &view, job, targets, ms)?;
        // What is drawn differently from the file, as `illume render` says it: the loader's
        // warnings, the shading method's, then the overrides' notices.
        let warnings = scene
            .warnings
            .iter()
            .chain(gpu.warnings())
            .cloned()
            .chain(crate::auto::unapplied_inputs(scene, &job.options.shading));
        let notices = warnings.map(|w| format!("warning: {w}")).chain(overrides).collect();
        Ok(Rendered { pixels, layers, notices, view })
    });
    (scene.lights, scene.ambient, scene.background) = kept;
    Ok(rendered?)
}

/// The image's frame, and the AOV frame when it needs one of its own.
fn frames(
    ctx: &Context,
    scene: &Scene,
    gpu: &GpuScene,
    view: &View,
    job: &Job,
    targets: &mut Vec<FrameTargets>,
    ms: &mut Phases,
) -> Result<(Vec<[f32; 4]>, Vec<Layer>)> {
    let aovs = &job.aovs;
    let aov_options = (!aovs.is_empty()).then(|| aov::frame_options(&job.options, aovs));
    // One frame gives both when the job's own options render through the AOV frame's G-buffer.
    let (first, second) = match aov_options {
        Some(a) if aov::frame_gives_aovs(&job.options) => (a, None),
        a => (job.options.clone(), a),
    };
    let mut frame = |options: &RenderOptions| -> Result<RenderOutput> {
        let t = frame_targets(ctx, targets, view, options)?;
        let start = Instant::now();
        let out = ctx.render_into(scene, gpu, view, options, &targets[t])?;
        let end = Instant::now();
        ms.render += (end - start).as_secs_f64() * 1e3;
        ms.spans.frames.push(FrameSpan { start, end, passes: out.passes.clone(), host: out.host });
        let (copies, passes): (Vec<_>, Vec<_>) = out.passes.iter().partition(|p| p.name == "readback");
        ms.gpu += passes.iter().map(|p| p.ms).sum::<f64>();
        ms.readback += copies.iter().map(|p| p.ms).sum::<f64>();
        Ok(out)
    };
    let out = frame(&first)?;
    let gbuffer = match &second {
        Some(options) => frame(options)?.gbuffer,
        None => out.gbuffer,
    };
    let layers = match gbuffer {
        Some(g) if !aovs.is_empty() => aov::layers(aovs, &g, view, scene)?,
        _ => Vec::new(),
    };
    Ok((out.pixels, layers))
}

/// The index in `targets` of targets for `view` and `options` (made when there are none): a batch
/// usually has one or two sizes, so two sets are kept.
fn frame_targets(ctx: &Context, targets: &mut Vec<FrameTargets>, view: &View, options: &RenderOptions) -> Result<usize> {
    let mesh_ids = options.read_gbuffer == GBufferRead::SurfacesAndMeshes;
    let fits = |t: &FrameTargets| {
        (t.extent.width, t.extent.height, t.requested, t.mesh.is_some()) == (view.width, view.height, options.layout, mesh_ids)
    };
    if let Some(i) = targets.iter().position(fits) {
        return Ok(i);
    }
    if targets.len() >= 2 {
        targets.remove(0);
    }
    let mut t = FrameTargets::new(ctx, view.width, view.height, options.layout)?;
    if mesh_ids {
        t = t.with_mesh_ids(ctx)?;
    }
    targets.push(t);
    Ok(targets.len() - 1)
}

fn upload(ctx: &Context, scene: Scene, ms: &mut Phases) -> Result<(Scene, GpuScene)> {
    let start = Instant::now();
    let gpu = GpuScene::new(ctx, &scene)?;
    ms.upload = start.elapsed().as_secs_f64() * 1e3;
    ms.spans.upload = Some((start, Instant::now()));
    Ok((scene, gpu))
}

/// On a worker: quantises and encodes one frame, then writes its files (each into a temporary
/// beside it), timing each step, and renames them into place together once every one is written: a
/// job whose file fails leaves none of its files, and what was at their paths stays.
fn encode_and_write(work: Work, options: &WriteOptions<'_>, worker: usize) -> ImageReport {
    let inputs: Vec<&std::path::Path> = work.inputs.iter().map(PathBuf::as_path).collect();
    let options = &WriteOptions { exposure: work.exposure, exr: work.exr, inputs: &inputs, ..*options };
    let mut r = work.report;
    let (w, h) = (work.width, work.height);
    let mut timed = |encode: &dyn Fn() -> Result<Vec<u8>>, path: &std::path::Path| -> Result<output::Staged> {
        let start = Instant::now();
        let bytes = encode()?;
        let encoded = Instant::now();
        r.ms.encode += (encoded - start).as_secs_f64() * 1e3;
        r.ms.spans.encode.push((worker, start, encoded));
        let written = output::stage_bytes(path, &bytes, &options.policy());
        let end = Instant::now();
        r.ms.write += (end - encoded).as_secs_f64() * 1e3;
        r.ms.spans.write.push((worker, encoded, end));
        written
    };
    let output = r.output.clone();
    let mut staged = Vec::new();
    let mut written = Ok(());
    // The output, unless it is one of the AOV files (an EXR whose first layer is the lit image).
    if !work.aov_files.iter().any(|f| f.beauty) {
        written =
            timed(&|| output::encode_for(&output, w, h, &work.pixels, work.transfer, options), &output).map(|f| staged.push(f));
    }
    // Each layer goes to one file: it is moved into the encoder, not copied.
    let mut layers = work.layers;
    for file in &work.aov_files {
        if written.is_err() {
            break;
        }
        if let Some(encode) = depth_encoding(file.format) {
            // Read from the depth layer, which an EXR file after it takes.
            let depth = layers.iter().find(|l| l.name == aov::Aov::Depth.name()).and_then(|l| match &l.channels[..] {
                [(_, aov::Samples::F32(d))] => Some(d.as_slice()),
                _ => None,
            });
            let encode = || {
                let depth = depth.ok_or("the image has no depth layer")?;
                encode(w, h, depth)
            };
            let encode = || encode().map_err(|message| Error::Output { path: file.path.clone(), message });
            written = timed(&encode, &file.path).map(|f| staged.push(f));
            continue;
        }
        let (mine, rest): (Vec<Layer>, Vec<Layer>) =
            layers.into_iter().partition(|l| file.aovs.iter().any(|a| a.name() == l.name));
        layers = rest;
        let mine = std::cell::Cell::new(Some(mine));
        let exposed = output::expose(&work.pixels, work.exposure);
        let beauty = file.beauty.then_some(&*exposed);
        let encode = || {
            aov::encode_exr_with_view(w, h, beauty, mine.take().unwrap_or_default(), work.exr, r.view.as_ref())
                .map_err(|message| Error::Output { path: file.path.clone(), message })
        };
        written = timed(&encode, &file.path).map(|f| staged.push(f));
    }
    if let (Some(path), Some(view), Ok(())) = (&work.camera_json, r.view.clone(), &written) {
        let encode = || {
            serde_json::to_vec_pretty(&view)
                .map_err(|e| Error::Output { path: path.clone(), message: format!("encoding failed: {e}") })
        };
        written = timed(&encode, path).map(|f| staged.push(f));
    }
    // Dropped uncommitted on a failure: the temporaries go, nothing of the job is renamed.
    let written = written.and_then(|()| {
        let start = Instant::now();
        let committed = output::commit_all(staged);
        r.ms.write += start.elapsed().as_secs_f64() * 1e3;
        committed
    });
    if let Err(e) = written {
        r.status = Status::Failed { class: ErrorClass::of(&e), message: crate::scene::printable(&e.to_string()).into_owned() };
    }
    r
}

/// The encoder of a depth file, None for an EXR.
type DepthEncoder = Box<dyn Fn(u32, u32, &[f32]) -> std::result::Result<Vec<u8>, String>>;

fn depth_encoding(format: aov::FileFormat) -> Option<DepthEncoder> {
    match format {
        aov::FileFormat::Exr => None,
        aov::FileFormat::DepthPng16 { scale } => Some(Box::new(move |w, h, d| aov::encode_depth_png16(w, h, d, scale))),
        aov::FileFormat::DepthNpy => Some(Box::new(aov::encode_npy)),
    }
}
