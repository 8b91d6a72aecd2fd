//! `illume batch --trace FILE`: the run as Chrome trace-event JSON (Perfetto, chrome://tracing), to
//! see the overlap: the render thread's load, upload and frames (prepare, record, submit+wait,
//! readback) on one row, their GPU passes on the next, scenes loaded ahead on the look-ahead row,
//! and each worker's encoding and writing on a row of its own.

use illume::batch::run::ImageReport;
use illume::output::Policy;
use illume_lab::profile::FrameSample;
use illume_lab::trace::{FrameTracks, HostPhase, Trace, Track};
use std::path::{Path, PathBuf};
use std::time::Instant;

pub struct BatchTrace {
    trace: Trace,
    frame: FrameTracks,
    loader: Track,
    workers: Vec<Track>,
}

impl BatchTrace {
    /// A trace whose time 0 is `origin`, with a row per worker.
    pub fn new(origin: Instant, workers: usize) -> Self {
        let mut trace = Trace::starting_at(origin);
        trace.name_process("illume batch");
        let frame = trace.frame_tracks("(render thread)");
        let loader = trace.track("scene look-ahead");
        let workers = (0..workers).map(|w| trace.track(&format!("worker {w} (encode, write)"))).collect();
        BatchTrace { trace, frame, loader, workers }
    }

    /// Adds one image's phases.
    pub fn image(&mut self, r: &ImageReport) {
        let s = &r.ms.spans;
        let label = format!("image {}: {}", r.index, r.output.display());
        let args = serde_json::json!({ "image": r.index, "line": r.line, "output": r.output.display().to_string() });
        if let Some((from, to, ahead)) = s.load {
            let track = if ahead { self.loader } else { self.frame.host };
            self.trace.span(track, &format!("load {}", r.scene.display()), from, to, args.clone());
        }
        if let Some((from, to)) = s.upload {
            self.trace.host_phase(self.frame.host, HostPhase::Upload, from, to);
        }
        for f in &s.frames {
            let host_ms = (f.end - f.start).as_secs_f64() * 1e3;
            let sample = FrameSample::from_parts(&f.passes, &f.host, 0.0, host_ms);
            let at = self.trace.us(f.start);
            self.trace.frame(self.frame, &label, at, &sample);
        }
        for (spans, phase) in [(&s.encode, "encode"), (&s.write, "write")] {
            for &(worker, from, to) in spans {
                if let Some(&track) = self.workers.get(worker) {
                    self.trace.span(track, &format!("{phase} {}", r.index), from, to, args.clone());
                }
            }
        }
    }

    /// Writes the trace under the output policy: never one of `files`' inputs or the batch's images.
    pub fn write(&self, path: &Path, files: &TraceFiles) -> illume::Result<()> {
        files.with_policy(|policy| self.trace.write(path, policy))
    }
}

/// What a batch's trace may not replace: the files the batch reads (the manifest, the scenes) and
/// the images it writes (all shards', another shard may be writing them now), and `--force`.
pub struct TraceFiles {
    pub replace: illume::output::Replace,
    pub inputs: Vec<PathBuf>,
    pub outputs: Vec<PathBuf>,
}

impl TraceFiles {
    fn with_policy<T>(&self, f: impl FnOnce(&Policy<'_>) -> T) -> T {
        let inputs: Vec<&Path> = self.inputs.iter().map(PathBuf::as_path).collect();
        let outputs: Vec<&Path> = self.outputs.iter().map(PathBuf::as_path).collect();
        f(&Policy { replace: self.replace, inputs: &inputs, outputs: &outputs })
    }

    /// Checks the trace's path before the run (a refused trace costs nothing).
    pub fn check(&self, path: &Path) -> illume::Result<()> {
        self.with_policy(|policy| illume::output::check_path(path, policy))
    }
}
