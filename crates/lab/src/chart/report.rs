//! The chart's files besides the images: the CSV (one row per point) and the summary (JSON for
//! scripts, Markdown for people) with the headline per method.

use super::pareto::{cheapest_within, Headline};
use super::{Row, RMSE_TARGET};
use illume::{Error, Result};
use std::fmt::Write as _;
use std::path::Path;

fn output_error(path: &Path, e: impl std::fmt::Display) -> Error {
    Error::Output { path: path.to_path_buf(), message: e.to_string() }
}

/// Writes every row, headers from the field names.
pub fn write_csv(path: &Path, rows: &[Row], policy: &illume::output::Policy<'_>) -> Result<()> {
    crate::csv_file::write(path, rows, policy)
}

/// One headline line, flattened for JSON.
#[derive(Clone, Debug, serde::Serialize)]
pub struct HeadlineLine {
    pub scene: String,
    pub specular: String,
    pub method: String,
    /// The cheapest point with RMSE ≤ 2/255 (None: no tessellation reached it).
    pub within_target: Option<PointRef>,
    /// The lowest RMSE the method reached at any tessellation.
    pub most_accurate: PointRef,
}

#[derive(Clone, Debug, serde::Serialize)]
pub struct PointRef {
    pub segments: u32,
    pub triangles: usize,
    pub position_encoding: String,
    pub normal_encoding: String,
    pub frame_ms: f64,
    pub host_frame_ms: f64,
    pub rmse: f64,
    pub highlight_loss: f64,
}

impl PointRef {
    fn of(r: &Row) -> Self {
        PointRef {
            segments: r.segments,
            triangles: r.triangles,
            position_encoding: r.position_encoding.clone(),
            normal_encoding: r.normal_encoding.clone(),
            frame_ms: r.frame_ms,
            host_frame_ms: r.host_frame_ms,
            rmse: r.rmse,
            highlight_loss: r.highlight_loss,
        }
    }

    fn layout(&self) -> String {
        if self.position_encoding == "n/a" {
            "n/a".into()
        } else {
            format!("{}/{}", self.position_encoding, self.normal_encoding)
        }
    }
}

/// What summary.json holds.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Summary {
    pub device: String,
    pub width: u32,
    pub height: u32,
    pub repeats: u32,
    pub points: usize,
    /// Wall-clock seconds of the whole sweep (truth, rendering and metrics).
    pub wall_s: f64,
    /// LP_NUM_THREADS as set for the run (lavapipe's rasteriser threads); None = unset.
    pub lp_num_threads: Option<String>,
    pub rmse_target: f64,
    pub headlines: Vec<HeadlineLine>,
}

impl Summary {
    pub fn new(rows: &[Row], repeats: u32, wall_s: f64) -> Self {
        let first = rows.first();
        let headlines = cheapest_within(rows, RMSE_TARGET)
            .into_iter()
            .map(|h: Headline| HeadlineLine {
                scene: h.scene,
                specular: h.specular,
                method: h.method,
                within_target: h.cheapest.map(|i| PointRef::of(&rows[i])),
                most_accurate: PointRef::of(&rows[h.most_accurate]),
            })
            .collect();
        Summary {
            device: first.map(|r| r.device.clone()).unwrap_or_default(),
            width: first.map_or(0, |r| r.width),
            height: first.map_or(0, |r| r.height),
            repeats,
            points: rows.len(),
            wall_s,
            lp_num_threads: std::env::var("LP_NUM_THREADS").ok(),
            rmse_target: RMSE_TARGET,
            headlines,
        }
    }

    /// The headline as a Markdown table (also what the CLI prints).
    pub fn markdown(&self) -> String {
        let mut s = String::new();
        let threads = self.lp_num_threads.as_deref().unwrap_or("unset");
        let _ = writeln!(s, "# illume chart summary\n");
        let _ = writeln!(s, "Device: {}, {}×{}, median of {} timed frames per point, {} points, sweep wall time {:.0} s (LP_NUM_THREADS {threads}).\n", self.device, self.width, self.height, self.repeats, self.points, self.wall_s);
        let _ = writeln!(
            s,
            "Per method: the cheapest tessellation with RMSE ≤ 2/255 (≈ {:.5}); where none reaches it, the best RMSE it got.\n",
            self.rmse_target
        );
        let _ = writeln!(s, "| scene | specular | method | cheapest ≤ 2/255: segments (triangles) | layout | GPU frame ms | host frame ms | RMSE | highlight loss | best RMSE reached (segments) |");
        let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|---|");
        for h in &self.headlines {
            let best = format!("{:.5} ({})", h.most_accurate.rmse, h.most_accurate.segments);
            match &h.within_target {
                Some(p) => {
                    let _ = writeln!(
                        s,
                        "| {} | {} | {} | {} ({}) | {} | {:.2} | {:.2} | {:.5} | {:.1} % | {best} |",
                        h.scene,
                        h.specular,
                        h.method,
                        p.segments,
                        p.triangles,
                        p.layout(),
                        p.frame_ms,
                        p.host_frame_ms,
                        p.rmse,
                        100.0 * p.highlight_loss
                    );
                }
                None => {
                    let _ = writeln!(s, "| {} | {} | {} | none | – | – | – | – | – | {best} |", h.scene, h.specular, h.method);
                }
            }
        }
        s
    }
}

/// Writes summary.json and summary.md into `dir` under `policy`.
pub fn write_summary(dir: &Path, summary: &Summary, policy: &illume::output::Policy<'_>) -> Result<()> {
    let json = dir.join("summary.json");
    let text = serde_json::to_string_pretty(summary).map_err(|e| output_error(&json, e))?;
    crate::out_file::write(&json, (text + "\n").as_bytes(), policy)?;
    crate::out_file::write(&dir.join("summary.md"), summary.markdown().as_bytes(), policy)
}
