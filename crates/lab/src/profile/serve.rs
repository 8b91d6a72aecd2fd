//! The lock-step protocol that compares two builds frame by frame: `illume profile
//! --compare-binary OTHER` runs each build as `illume profile --serve [scene and device flags]` and
//! alternates frames between them. One JSON object per line (docs/profiling.md):
//!
//! 1. The child loads the scene, makes its device, uploads, renders its first frame and its
//!    warm-up frames, then writes `{"hello": {"protocol": 1, "commit", "device", "first_frame"}}`.
//! 2. For each line `frame` on its stdin it renders one frame and writes `{"frame": FrameSample}`.
//! 3. At `quit` or the end of its stdin it exits 0. On an error it writes `{"error": "one line"}`
//!    and exits 1.
//!
//! Only one process renders at a time (the parent waits for each answer), so the two builds never
//! compete for the CPU.

use super::FrameSample;
use serde::{Deserialize, Serialize};
use std::io::{BufRead, BufReader, Read, Write};
use std::process::{Child, ChildStdin, ChildStdout, Command, Stdio};
use std::thread::JoinHandle;

pub const PROTOCOL: u32 = 1;
/// The request for one frame.
pub const FRAME: &str = "frame";
pub const QUIT: &str = "quit";

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Hello {
    pub protocol: u32,
    pub commit: String,
    pub device: String,
    pub first_frame: FrameSample,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Message {
    Hello(Hello),
    Frame(FrameSample),
    Error(String),
}

fn send(out: &mut impl Write, m: &Message) -> Result<(), String> {
    let line = serde_json::to_string(m).map_err(|e| e.to_string())?;
    writeln!(out, "{line}").and_then(|_| out.flush()).map_err(|e| format!("cannot write to the parent: {e}"))
}

/// The child's side: says hello, then answers each request with a frame from `render`. An error
/// is sent to the parent and returned.
pub fn serve(
    input: impl BufRead,
    mut output: impl Write,
    hello: Hello,
    mut render: impl FnMut() -> Result<FrameSample, String>,
) -> Result<(), String> {
    send(&mut output, &Message::Hello(hello))?;
    for line in input.lines() {
        let line = line.map_err(|e| format!("cannot read the parent's request: {e}"))?;
        match line.trim() {
            FRAME => match render() {
                Ok(f) => send(&mut output, &Message::Frame(f))?,
                Err(e) => {
                    send(&mut output, &Message::Error(e.clone()))?;
                    return Err(e);
                }
            },
            QUIT => return Ok(()),
            other => {
                let e = format!("unknown request {other:?} (expected {FRAME:?} or {QUIT:?})");
                send(&mut output, &Message::Error(e.clone()))?;
                return Err(e);
            }
        }
    }
    Ok(())
}

/// The parent's side: one child build.
pub struct Server {
    /// How the child is named in messages (its executable).
    pub label: String,
    pub hello: Hello,
    child: Child,
    stdin: ChildStdin,
    stdout: BufReader<ChildStdout>,
    /// The child's standard error, collected (its last line explains an exit without an answer).
    stderr: Option<JoinHandle<String>>,
}

impl Server {
    /// Starts `command` (an `illume profile --serve …`) and reads its hello.
    pub fn spawn(label: &str, mut command: Command) -> Result<Self, String> {
        let mut child = command
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .map_err(|e| format!("{label}: cannot start: {e}"))?;
        let stdin = child.stdin.take().expect("piped");
        let stdout = BufReader::new(child.stdout.take().expect("piped"));
        // Drained on a thread, so a chatty child never blocks on a full pipe.
        let mut err = child.stderr.take().expect("piped");
        let stderr = Some(std::thread::spawn(move || {
            let mut text = String::new();
            let _ = err.read_to_string(&mut text);
            text
        }));
        let mut s = Server {
            label: label.to_string(),
            hello: Hello { protocol: 0, commit: String::new(), device: String::new(), first_frame: empty_frame() },
            child,
            stdin,
            stdout,
            stderr,
        };
        match s.read()? {
            Message::Hello(h) if h.protocol == PROTOCOL => s.hello = h,
            Message::Hello(h) => {
                return Err(format!("{label}: speaks profile protocol {}, this build {PROTOCOL}", h.protocol));
            }
            other => return Err(format!("{label}: expected a hello, got {other:?}")),
        }
        Ok(s)
    }

    fn read(&mut self) -> Result<Message, String> {
        let mut line = String::new();
        let n = self.stdout.read_line(&mut line).map_err(|e| format!("{}: cannot read its answer: {e}", self.label))?;
        if n == 0 {
            let status = self.child.wait().map(|s| s.to_string()).unwrap_or_else(|e| e.to_string());
            let stderr = self.stderr.take().and_then(|t| t.join().ok()).unwrap_or_default();
            let last = stderr.lines().rev().find(|l| !l.trim().is_empty()).map(str::trim);
            return Err(format!(
                "{}: exited ({status}) without answering: {}",
                self.label,
                last.unwrap_or("no message; is it an illume build with `profile --serve`?")
            ));
        }
        match serde_json::from_str(&line) {
            Ok(Message::Error(e)) => Err(format!("{}: {e}", self.label)),
            Ok(m) => Ok(m),
            Err(e) => Err(format!("{}: not a profile protocol line ({e}): {}", self.label, line.trim())),
        }
    }

    /// One frame, rendered by the child.
    pub fn frame(&mut self) -> Result<FrameSample, String> {
        writeln!(self.stdin, "{FRAME}")
            .and_then(|_| self.stdin.flush())
            .map_err(|e| format!("{}: cannot ask: {e}", self.label))?;
        match self.read()? {
            Message::Frame(f) => Ok(f),
            other => Err(format!("{}: expected a frame, got {other:?}", self.label)),
        }
    }

    /// Tells the child to exit and waits for it.
    pub fn quit(mut self) -> Result<(), String> {
        let _ = writeln!(self.stdin, "{QUIT}");
        drop(self.stdin);
        let status = self.child.wait().map_err(|e| format!("{}: {e}", self.label))?;
        if status.success() {
            Ok(())
        } else {
            Err(format!("{}: exited with {status}", self.label))
        }
    }
}

fn empty_frame() -> FrameSample {
    FrameSample {
        at_ms: 0.0,
        host_ms: 0.0,
        gpu_ms: 0.0,
        prepare_ms: 0.0,
        record_ms: 0.0,
        submit_wait_ms: 0.0,
        readback_ms: 0.0,
        passes: Vec::new(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_child_answers_each_request_and_stops_at_quit() {
        let hello = Hello { protocol: PROTOCOL, commit: "abc".into(), device: "dev".into(), first_frame: empty_frame() };
        let mut n = 0.0;
        let mut out = Vec::new();
        serve("frame\nframe\nquit\nframe\n".as_bytes(), &mut out, hello.clone(), || {
            n += 1.0;
            Ok(FrameSample { gpu_ms: n, ..empty_frame() })
        })
        .unwrap();
        let lines: Vec<Message> = String::from_utf8(out).unwrap().lines().map(|l| serde_json::from_str(l).unwrap()).collect();
        assert_eq!(lines.len(), 3, "{lines:?}");
        assert_eq!(lines[0], Message::Hello(hello.clone()));
        assert_eq!(lines[2], Message::Frame(FrameSample { gpu_ms: 2.0, ..empty_frame() }));

        let mut out = Vec::new();
        let e = serve("dance\n".as_bytes(), &mut out, hello, || Ok(empty_frame())).unwrap_err();
        assert!(e.contains("dance"));
        let text = String::from_utf8(out).unwrap();
        assert!(text.lines().nth(1).unwrap().starts_with("{\"error\":"), "{text}");
    }
}
