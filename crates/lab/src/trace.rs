//! Chrome trace-event JSON (the "JSON Object Format" of Google's Trace Event Format document),
//! which Perfetto (ui.perfetto.dev) and chrome://tracing open directly:
//! `{"traceEvents": [{"name", "ph": "X", "ts": µs, "dur": µs, "pid", "tid", "args"}, …]}`.
//!
//! Each [`Track`] is one (pid, tid) row, named by a `thread_name` metadata event. Complete events
//! ("X") on one track nest when one contains the other: a frame's span holds its phases. Times are
//! µs from the trace's origin (an [`Instant`] taken when it starts).

use illume::Result;
use serde::Serialize;
use std::path::Path;
use std::time::Instant;

/// What the host does for a render, in the order it happens; one name each on the host track.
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

/// One row of the trace.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Track {
    pub pid: u32,
    pub tid: u32,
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
}

impl Trace {
    /// A trace whose time 0 is `origin`.
    pub fn new(origin: Instant) -> Self {
        Trace { origin, events: Vec::new() }
    }

    /// Names process `pid` (its group of tracks).
    pub fn name_process(&mut self, pid: u32, name: &str) {
        self.events.push(Event {
            name: "process_name".into(),
            ph: "M",
            ts: None,
            dur: None,
            pid,
            tid: 0,
            args: serde_json::json!({ "name": name }),
        });
    }

    /// A track named `name`, placed by its tid among its process's tracks.
    pub fn track(&mut self, pid: u32, tid: u32, name: &str) -> Track {
        let meta = |name: &str, args| Event { name: name.into(), ph: "M", ts: None, dur: None, pid, tid, args };
        self.events.push(meta("thread_name", serde_json::json!({ "name": name })));
        self.events.push(meta("thread_sort_index", serde_json::json!({ "sort_index": tid })));
        Track { pid, tid }
    }

    /// µs from the origin to `t` (0 for a time before it).
    pub fn us(&self, t: Instant) -> f64 {
        t.saturating_duration_since(self.origin).as_secs_f64() * 1e6
    }

    /// A complete event from `ts` µs lasting `dur` µs, with `args` (null for none).
    pub fn complete(&mut self, track: Track, name: &str, ts: f64, dur: f64, args: serde_json::Value) {
        self.events.push(Event {
            name: name.into(),
            ph: "X",
            ts: Some(ts),
            dur: Some(dur.max(0.0)),
            pid: track.pid,
            tid: track.tid,
            args,
        });
    }

    /// A complete event from `from` to `to`.
    pub fn span(&mut self, track: Track, name: &str, from: Instant, to: Instant, args: serde_json::Value) {
        let ts = self.us(from);
        self.complete(track, name, ts, self.us(to) - ts, args);
    }

    /// A host phase that began `from_us` into the trace and took `ms`; returns its end (µs).
    pub fn phase(&mut self, track: Track, phase: HostPhase, from_us: f64, ms: f64) -> f64 {
        self.complete(track, phase.name(), from_us, ms * 1e3, serde_json::Value::Null);
        from_us + ms * 1e3
    }

    /// The trace as JSON: the events in the order they were added.
    pub fn to_json(&self) -> serde_json::Value {
        serde_json::json!({ "traceEvents": self.events, "displayTimeUnit": "ms" })
    }

    /// Writes the trace to `path` (replaced whole: a failed write leaves no partial file).
    pub fn write(&self, path: &Path) -> Result<()> {
        crate::out_file::write_json(path, &self.to_json())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn events_carry_the_fields_the_format_needs() {
        let origin = Instant::now();
        let mut t = Trace::new(origin);
        t.name_process(1, "illume profile");
        let host = t.track(1, 1, "host");
        let end = t.phase(host, HostPhase::Load, 0.0, 2.5);
        assert_eq!(end, 2500.0);
        t.span(host, "frame 0", origin, origin + std::time::Duration::from_micros(40), serde_json::json!({ "frame": 0 }));
        let json = t.to_json();
        let events = json["traceEvents"].as_array().unwrap();
        let complete: Vec<_> = events.iter().filter(|e| e["ph"] == "X").collect();
        assert_eq!(complete.len(), 2);
        assert_eq!(complete[0]["name"], "load");
        assert_eq!(complete[0]["dur"], 2500.0);
        assert_eq!(complete[1]["dur"].as_f64().unwrap().round(), 40.0);
        for e in complete {
            for key in ["name", "ph", "ts", "dur", "pid", "tid"] {
                assert!(e.get(key).is_some(), "{e} lacks {key}");
            }
        }
        let names: Vec<_> = events.iter().filter(|e| e["name"] == "thread_name").map(|e| &e["args"]["name"]).collect();
        assert_eq!(names, ["host"]);
    }
}
