//! Chrome trace-event JSON (the "JSON Object Format" of Google's Trace Event Format document),
//! which Perfetto (ui.perfetto.dev) and chrome://tracing open directly:
//! `{"traceEvents": [{"name", "ph": "X", "ts": µs, "dur": µs, "pid", "tid", "args"}, …]}`.
//!
//! One [`Trace`] is one process in the viewer; each [`Track`] is a row of it, named, in the order
//! the tracks were made. Complete events ("X") on one track nest when one contains the other: a
//! frame's span holds its host phases. Times are µs from the trace's origin.
//!
//! Any command that renders can trace itself (`illume profile --trace` does; the engine cannot
//! depend on this crate, so a caller in the command line does it):
//!
//! ```no_run
//! # fn main() -> illume::Result<()> {
//! use illume_lab::trace::{HostPhase, Trace};
//! use std::time::Instant;
//! # let (ctx, scene, gpu, view, options, targets): (illume::Context, illume::Scene, illume::GpuScene, illume::camera::View, illume::RenderOptions, illume::FrameTargets) = todo!();
//! let mut trace = Trace::new(); // time 0 is now
//! trace.name_process("illume batch");
//! let frame = trace.frame_tracks(""); // rows "host" and "GPU"
//! let encoder = trace.track("encode worker 1");
//!
//! let start = Instant::now();
//! let out = ctx.render_into(&scene, &gpu, &view, &options, &targets)?;
//! // The frame's span with prepare, record, submit+wait and readback on "host", its passes on "GPU".
//! trace.render(frame, "image 0: out/a.png", start, Instant::now(), &out);
//!
//! let (t0, t1, t2) = (Instant::now(), Instant::now(), Instant::now()); // around encoding, writing
//! trace.host_phase(encoder, HostPhase::Encode, t0, t1);
//! trace.host_phase(encoder, HostPhase::Write, t1, t2);
//! trace.write(std::path::Path::new("run.trace.json"), &illume::output::Policy::default())?;
//! # Ok(()) }
//! ```

use crate::profile::FrameSample;
use illume::{RenderOutput, Result};
use serde::Serialize;
use std::path::Path;
use std::time::Instant;

/// What the host does for a render, in the order it happens; one name each on a host track.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum HostPhase {
    /// Reading and validating the glTF.
    Load,
    /// Creating the device and its pipeline cache.
    Context,
    /// Copying the scene's buffers to the device.
    Upload,
    /// Creating one frame size's images.
    Targets,
    /// Planning the frame, writing its lights, making its passes (pipelines on first use).
    Prepare,
    Record,
    /// Submitting the command buffer and waiting for its fence (the GPU's work).
    SubmitWait,
    Readback,
    /// Encoding the image (PNG, EXR).
    Encode,
    /// Writing the file.
    Write,
}

impl HostPhase {
    pub fn name(self) -> &'static str {
        match self {
            HostPhase::Load => "load",
            HostPhase::Context => "context",
            HostPhase::Upload => "upload",
            HostPhase::Targets => "targets",
            HostPhase::Prepare => "prepare",
            HostPhase::Record => "record",
            HostPhase::SubmitWait => "submit+wait",
            HostPhase::Readback => "readback",
            HostPhase::Encode => "encode",
            HostPhase::Write => "write",
        }
    }
}

/// The process every event is in (a trace is one process in the viewer).
const PID: u32 = 1;

/// One row of the trace, made by [`Trace::track`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Track {
    tid: u32,
}

/// The two rows one renderer's frames go on: its host phases, and its GPU passes.
#[derive(Clone, Copy, Debug)]
pub struct FrameTracks {
    pub host: Track,
    pub gpu: Track,
}

#[derive(Serialize)]
struct Event {
    name: String,
    ph: &'static str,
    /// µs (fractions allowed by the format).
    #[serde(skip_serializing_if = "Option::is_none")]
    ts: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    dur: Option<f64>,
    pid: u32,
    tid: u32,
    #[serde(skip_serializing_if = "serde_json::Value::is_null")]
    args: serde_json::Value,
}

/// A trace being collected.
pub struct Trace {
    origin: Instant,
    events: Vec<Event>,
    tracks: u32,
}

impl Default for Trace {
    fn default() -> Self {
        Self::new()
    }
}

impl Trace {
    /// A trace whose time 0 is now.
    pub fn new() -> Self {
        Self::starting_at(Instant::now())
    }

    /// A trace whose time 0 is `origin`.
    pub fn starting_at(origin: Instant) -> Self {
        Trace { origin, events: Vec::new(), tracks: 0 }
    }

    fn meta(&mut self, name: &str, tid: u32, args: serde_json::Value) {
        self.events.push(Event { name: name.into(), ph: "M", ts: None, dur: None, pid: PID, tid, args });
    }

    /// Names the trace's process (the title of its group of rows).
    pub fn name_process(&mut self, name: &str) {
        self.meta("process_name", 0, serde_json::json!({ "name": name }));
    }

    /// A new row named `name`, below those made before it.
    pub fn track(&mut self, name: &str) -> Track {
        self.tracks += 1;
        let tid = self.tracks;
        self.meta("thread_name", tid, serde_json::json!({ "name": name }));
        self.meta("thread_sort_index", tid, serde_json::json!({ "sort_index": tid }));
        Track { tid }
    }

    /// Rows "host LABEL" and "GPU LABEL" ("host" and "GPU" for an empty label).
    pub fn frame_tracks(&mut self, label: &str) -> FrameTracks {
        let name = |what: &str| if label.is_empty() { what.to_string() } else { format!("{what} {label}") };
        FrameTracks { host: self.track(&name("host")), gpu: self.track(&name("GPU")) }
    }

    /// µs from the origin to `t` (0 for a time before it).
    pub fn us(&self, t: Instant) -> f64 {
        t.saturating_duration_since(self.origin).as_secs_f64() * 1e6
    }

    /// An event on `track` from `ts` µs lasting `dur` µs, with `args` (`Value::Null` for none).
    pub fn complete(&mut self, track: Track, name: &str, ts: f64, dur: f64, args: serde_json::Value) {
        self.events.push(Event {
            name: name.into(),
            ph: "X",
            ts: Some(ts),
            dur: Some(dur.max(0.0)),
            pid: PID,
            tid: track.tid,
            args,
        });
    }

    /// An event on `track` from `from` to `to`.
    pub fn span(&mut self, track: Track, name: &str, from: Instant, to: Instant, args: serde_json::Value) {
        let ts = self.us(from);
        self.complete(track, name, ts, self.us(to) - ts, args);
    }

    /// A host phase from `from` to `to`.
    pub fn host_phase(&mut self, track: Track, phase: HostPhase, from: Instant, to: Instant) {
        self.span(track, phase.name(), from, to, serde_json::Value::Null);
    }

    /// A frame `Context::render_into` rendered from `start` to `end`, as `name`: see [`Self::frame`].
    pub fn render(&mut self, tracks: FrameTracks, name: &str, start: Instant, end: Instant, out: &RenderOutput) {
        let host_ms = end.saturating_duration_since(start).as_secs_f64() * 1e3;
        let start_us = self.us(start);
        self.frame(tracks, name, start_us, &FrameSample::new(out, 0.0, host_ms));
    }

    /// Frame `s`, begun `start_us` into the trace, as `name`: on the host track a span of the whole
    /// frame holding its phases (prepare, record, submit+wait, readback) one after the other; on
    /// the GPU track its passes, placed from the start of submit+wait by their timestamps (the GPU
    /// clock's offset from the host's is not measured, so the GPU's work is drawn as if it began
    /// at the submit).
    pub fn frame(&mut self, tracks: FrameTracks, name: &str, start_us: f64, s: &FrameSample) {
        let args = serde_json::json!({ "host_ms": s.host_ms, "gpu_span_ms": s.gpu_ms });
        self.complete(tracks.host, name, start_us, s.host_ms * 1e3, args);
        let mut t = start_us;
        for (phase, ms) in [
            (HostPhase::Prepare, s.prepare_ms),
            (HostPhase::Record, s.record_ms),
            (HostPhase::SubmitWait, s.submit_wait_ms),
            (HostPhase::Readback, s.readback_ms),
        ] {
            if phase == HostPhase::SubmitWait {
                for p in &s.passes {
                    let args = serde_json::json!({
                        "frame": name,
                        "vertex_invocations": p.vertex_invocations,
                        "fragment_invocations": p.fragment_invocations,
                        "compute_invocations": p.compute_invocations,
                    });
                    self.complete(tracks.gpu, &p.name, t + p.start_ms * 1e3, p.gpu_ms * 1e3, args);
                }
            }
            self.complete(tracks.host, phase.name(), t, ms * 1e3, serde_json::Value::Null);
            t += ms * 1e3;
        }
    }

    /// The trace as JSON: the events in the order they were added.
    pub fn to_json(&self) -> serde_json::Value {
        serde_json::json!({ "traceEvents": self.events, "displayTimeUnit": "ms" })
    }

    /// Writes the trace to `path` under `policy` (replaced whole: a failed write leaves no partial file).
    pub fn write(&self, path: &Path, policy: &illume::output::Policy<'_>) -> Result<()> {
        crate::out_file::write_json(path, &self.to_json(), policy)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::profile::PassSample;
    use std::time::Duration;

    fn pass(name: &str, start_ms: f64, gpu_ms: f64) -> PassSample {
        PassSample {
            name: name.into(),
            gpu_ms,
            start_ms,
            vertex_invocations: None,
            fragment_invocations: None,
            compute_invocations: Some(7),
        }
    }

    #[test]
    fn host_phases_and_gpu_passes_go_on_their_tracks() {
        let origin = Instant::now();
        let mut t = Trace::starting_at(origin);
        t.name_process("illume test");
        let f = t.frame_tracks("");
        let worker = t.track("worker");
        t.host_phase(f.host, HostPhase::Load, origin, origin + Duration::from_micros(2500));
        let frame = FrameSample {
            at_ms: 0.0,
            host_ms: 10.0,
            gpu_ms: 7.5,
            prepare_ms: 1.0,
            record_ms: 0.5,
            submit_wait_ms: 8.0,
            readback_ms: 0.5,
            passes: vec![pass("gbuffer", 0.0, 3.0), pass("lighting", 3.5, 4.0)],
        };
        t.frame(f, "frame 0", 3000.0, &frame);
        t.host_phase(worker, HostPhase::Encode, origin + Duration::from_millis(13), origin + Duration::from_millis(15));

        let json = t.to_json();
        let events = json["traceEvents"].as_array().unwrap();
        for e in events {
            assert_eq!(e["pid"], 1, "{e}");
        }
        let names: Vec<_> =
            events.iter().filter(|e| e["name"] == "thread_name").map(|e| (&e["tid"], &e["args"]["name"])).collect();
        assert_eq!(names, [(&1.into(), &"host".into()), (&2.into(), &"GPU".into()), (&3.into(), &"worker".into())]);
        let on = |tid: u64| -> Vec<(String, f64, f64)> {
            events
                .iter()
                .filter(|e| e["ph"] == "X" && e["tid"] == tid)
                .map(|e| {
                    for key in ["name", "ph", "ts", "dur", "pid", "tid"] {
                        assert!(e.get(key).is_some(), "{e} lacks {key}");
                    }
                    (e["name"].as_str().unwrap().to_string(), e["ts"].as_f64().unwrap(), e["dur"].as_f64().unwrap())
                })
                .collect()
        };
        let close = |a: &[(String, f64, f64)], b: &[(&str, f64, f64)]| {
            a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.0 == y.0 && (x.1 - y.1).abs() < 0.01 && (x.2 - y.2).abs() < 0.01)
        };
        let host = on(1);
        let want = [
            ("load", 0.0, 2500.0),
            ("frame 0", 3000.0, 10_000.0),
            ("prepare", 3000.0, 1000.0),
            ("record", 4000.0, 500.0),
            ("submit+wait", 4500.0, 8000.0),
            ("readback", 12_500.0, 500.0),
        ];
        assert!(close(&host, &want), "{host:?}");
        // The passes start at submit+wait's start, each offset by its first timestamp.
        let gpu = on(2);
        assert!(close(&gpu, &[("gbuffer", 4500.0, 3000.0), ("lighting", 8000.0, 4000.0)]), "{gpu:?}");
        let worker = on(3);
        assert!(close(&worker, &[("encode", 13_000.0, 2000.0)]), "{worker:?}");
    }
}
