//! The benchmark chart: frame time against light count (log–log), one series per variant and
//! resolution (colour = variant; thick with filled markers = the largest resolution, thin = smaller).
//! PNG and SVG.

use super::perf::{PerfRow, VARIANTS};
use crate::plot::{draw_error as err, Figure};
use illume::Result;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

const SIZE: (u32, u32) = (1000, 700);
const COLORS: [RGBColor; 5] =
    [RGBColor(0, 114, 178), RGBColor(213, 94, 0), RGBColor(0, 158, 115), RGBColor(204, 121, 167), RGBColor(86, 180, 233)];

fn draw<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, rows: &[PerfRow]) -> std::result::Result<(), String> {
    root.fill(&WHITE).map_err(err)?;
    let rows: Vec<&PerfRow> = rows.iter().filter(|r| r.experiment == "lights").collect();
    let max_lights = rows.iter().map(|r| r.lights).max().unwrap_or(1) as f64;
    let (lo, hi) = rows.iter().fold((f64::MAX, 0.0f64), |(lo, hi), r| (lo.min(r.frame_ms), hi.max(r.frame_ms)));
    let device = rows.first().map(|r| r.device.clone()).unwrap_or_default();
    let mut chart = ChartBuilder::on(root)
        .caption(format!("Frame time vs light count — {device}"), ("sans-serif", 24))
        .margin(20)
        .x_label_area_size(50)
        .y_label_area_size(70)
        .build_cartesian_2d((0.8f64..max_lights * 1.25).log_scale(), (lo.max(1e-3) * 0.7..hi * 1.4).log_scale())
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_desc("local lights (point + spot, KHR range)")
        .y_desc("GPU frame time (ms, all passes; CPU baseline: wall time of its lighting loop)")
        .label_style(("sans-serif", 15))
        .draw()
        .map_err(err)?;
    let mut resolutions: Vec<(u32, u32)> = rows.iter().map(|r| (r.width, r.height)).collect();
    resolutions.sort();
    resolutions.dedup();
    for (vi, variant) in VARIANTS.iter().enumerate() {
        for (ri, &(w, h)) in resolutions.iter().enumerate() {
            let mut pts: Vec<(f64, f64)> = rows
                .iter()
                .filter(|r| r.variant == *variant && (r.width, r.height) == (w, h))
                .map(|r| (r.lights as f64, r.frame_ms))
                .collect();
            if pts.is_empty() {
                continue;
            }
            pts.sort_by(|a, b| a.0.total_cmp(&b.0));
            let color = COLORS[vi % COLORS.len()];
            let largest = ri + 1 == resolutions.len();
            let style = ShapeStyle { color: color.to_rgba(), filled: largest, stroke_width: if largest { 3 } else { 1 } };
            chart
                .draw_series(LineSeries::new(pts.clone(), style))
                .map_err(err)?
                .label(format!("{variant}, {w}×{h}"))
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], style));
            chart.draw_series(pts.iter().map(|&p| Circle::new(p, 4, style))).map_err(err)?;
        }
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperLeft)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 14))
        .draw()
        .map_err(err)
}

/// The light-count plot of a sweep's rows.
struct Plot<'a>(&'a [PerfRow]);

impl Figure for Plot<'_> {
    fn size(&self) -> (u32, u32) {
        SIZE
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> std::result::Result<(), String> {
        draw(root, self.0)
    }
}

pub fn write_svg(path: &Path, rows: &[PerfRow], policy: &illume::output::Policy<'_>) -> Result<()> {
    crate::plot::write_svg(path, &Plot(rows), policy)
}

pub fn write_png(path: &Path, rows: &[PerfRow], policy: &illume::output::Policy<'_>) -> Result<()> {
    crate::plot::write_png(path, &Plot(rows), policy)
}
