//! The chart image: one panel per (scene, specular model) — points in one panel share one truth, so
//! their errors compare — with GPU frame time on x and RMSE on y, both log scale. Each method is a
//! series (colour and marker), its points joined in tessellation order and labelled with the segment
//! count; Phong has one series per G-buffer layout. The Pareto front of the panel is a dashed black
//! line, the 2/255 target a red line. The same drawing goes to SVG (text as text) and PNG (text
//! rasterised with ab_glyph from the DejaVu Sans in assets/fonts/, so no system font library).

use super::pareto::pareto_front;
use super::{Row, RMSE_TARGET};
use crate::plot::{draw_error as err, Figure};
use illume::Result;
use plotters::chart::SeriesAnno;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::path::Path;

const PANEL: (u32, u32) = (820, 620);
const TITLE_HEIGHT: u32 = 64;

/// Image size for `rows`: panels in a grid, scenes down, specular models across.
fn layout(rows: &[Row]) -> (Vec<String>, Vec<String>, (u32, u32)) {
    let mut scenes: Vec<String> = Vec::new();
    let mut speculars: Vec<String> = Vec::new();
    for r in rows {
        if !scenes.contains(&r.scene) {
            scenes.push(r.scene.clone());
        }
        if !speculars.contains(&r.specular) {
            speculars.push(r.specular.clone());
        }
    }
    let size = (PANEL.0 * speculars.len().max(1) as u32, PANEL.1 * scenes.len().max(1) as u32 + TITLE_HEIGHT);
    (scenes, speculars, size)
}

/// The chart of a sweep's rows.
struct Chart<'a>(&'a [Row]);

impl Figure for Chart<'_> {
    fn size(&self) -> (u32, u32) {
        layout(self.0).2
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> std::result::Result<(), String> {
        draw(root, self.0)
    }
}

pub fn write_svg(path: &Path, rows: &[Row], policy: &illume::output::Policy<'_>) -> Result<()> {
    crate::plot::write_svg(path, &Chart(rows), policy)
}

pub fn write_png(path: &Path, rows: &[Row], policy: &illume::output::Policy<'_>) -> Result<()> {
    crate::plot::write_png(path, &Chart(rows), policy)
}

/// Colour of a series: one hue per method; Phong's layouts are shades of blue.
fn color(method: &str, layout_index: usize) -> RGBColor {
    match method {
        "flat" => RGBColor(230, 120, 20),
        "gouraud" => RGBColor(30, 150, 60),
        "forward" => RGBColor(150, 60, 170),
        _ => [RGBColor(30, 80, 210), RGBColor(100, 170, 250), RGBColor(10, 30, 110), RGBColor(0, 170, 190)][layout_index % 4],
    }
}

/// Flat: square, Gouraud: triangle, Phong (and forward): circle — so the series read in grey too.
fn draw_markers<DB: DrawingBackend>(
    chart: &mut ChartContext<'_, DB, Chart2d>,
    method: &str,
    xy: &[(f64, f64)],
    c: RGBColor,
) -> std::result::Result<(), String> {
    let style = c.filled();
    match method {
        "flat" => {
            chart.draw_series(xy.iter().map(|&p| EmptyElement::at(p) + Rectangle::new([(-4, -4), (4, 4)], style))).map_err(err)?
        }
        "gouraud" => {
            chart.draw_series(xy.iter().map(|&p| EmptyElement::at(p) + TriangleMarker::new((0, 0), 6, style))).map_err(err)?
        }
        _ => chart.draw_series(xy.iter().map(|&p| EmptyElement::at(p) + Circle::new((0, 0), 4, style))).map_err(err)?,
    };
    Ok(())
}

/// The legend entry's marker, matching [`draw_markers`] (legend elements may not carry the backend
/// type, so the shapes are placed in pixel coordinates directly).
fn legend_marker<DB: DrawingBackend>(anno: &mut SeriesAnno<'_, DB>, method: &str, c: RGBColor) {
    let style = c.filled();
    match method {
        "flat" => anno.legend(move |(x, y)| Rectangle::new([(x + 6, y - 4), (x + 14, y + 4)], style)),
        "gouraud" => anno.legend(move |(x, y)| TriangleMarker::new((x + 10, y), 6, style)),
        _ => anno.legend(move |(x, y)| Circle::new((x + 10, y), 4, style)),
    };
}

type Chart2d = Cartesian2d<LogCoord<f64>, LogCoord<f64>>;

fn draw<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, rows: &[Row]) -> std::result::Result<(), String> {
    root.fill(&WHITE).map_err(err)?;
    let (scenes, speculars, _) = layout(rows);
    let Some(first) = rows.first() else { return Err("no points to chart".into()) };
    // Two header lines: what is plotted, then where it was measured (the CSV is not needed to read it).
    let (header, body) = root.split_vertically(TITLE_HEIGHT);
    let centre = |size: i32| TextStyle::from(("sans-serif", size).into_font()).pos(Pos::new(HPos::Center, VPos::Top));
    let mid = (header.dim_in_pixel().0 / 2) as i32;
    header
        .draw(&Text::new(
            "illume chart: GPU frame time vs error against the f64 truth (lower left is better)",
            (mid, 6),
            centre(22),
        ))
        .map_err(err)?;
    let subtitle =
        format!("{}, {}×{} pixels, median of {} timed frames per point", first.device, first.width, first.height, first.repeats);
    header.draw(&Text::new(subtitle, (mid, 36), centre(16))).map_err(err)?;
    // Shared axes over all panels, so panels compare at a glance.
    let finite = |v: f64| v.is_finite() && v > 0.0;
    let xs: Vec<f64> = rows.iter().map(|r| r.frame_ms).filter(|&v| finite(v)).collect();
    let ys: Vec<f64> = rows.iter().map(|r| r.rmse).filter(|&v| finite(v)).chain([RMSE_TARGET]).collect();
    let (x0, x1) = (xs.iter().copied().fold(f64::INFINITY, f64::min), xs.iter().copied().fold(0.0, f64::max));
    let (y0, y1) = (ys.iter().copied().fold(f64::INFINITY, f64::min), ys.iter().copied().fold(0.0, f64::max));
    let (x0, x1) = if x0.is_finite() { (x0 / 1.25, x1 * 1.25) } else { (0.1, 10.0) };
    let (y0, y1) = (y0 / 1.6, y1 * 1.6);

    let panels = body.split_evenly((scenes.len(), speculars.len()));
    for (si, scene) in scenes.iter().enumerate() {
        for (pi, specular) in speculars.iter().enumerate() {
            let area = &panels[si * speculars.len() + pi];
            let points: Vec<&Row> = rows.iter().filter(|r| &r.scene == scene && &r.specular == specular).collect();
            let mut chart = ChartBuilder::on(area)
                .caption(format!("{scene}, {specular} specular"), ("sans-serif", 20))
                .margin(12)
                .x_label_area_size(48)
                .y_label_area_size(78)
                .build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())
                .map_err(err)?;
            chart
                .configure_mesh()
                .x_desc("GPU frame time, all passes (ms, log scale)")
                .y_desc("RMSE vs f64 truth (linear, 1 = full scale, log)")
                .x_labels(14)
                .y_labels(12)
                .label_style(("sans-serif", 14))
                .axis_desc_style(("sans-serif", 16))
                .x_label_formatter(&|v| round_label(*v))
                .y_label_formatter(&|v| round_label(*v))
                .light_line_style(WHITE)
                .draw()
                .map_err(err)?;

            let red = RGBColor(200, 30, 30);
            chart
                .draw_series(DashedLineSeries::new([(x0, RMSE_TARGET), (x1, RMSE_TARGET)], 8, 5, red.stroke_width(2)))
                .map_err(err)?
                .label("RMSE 2/255 target")
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], red.stroke_width(2)));
            let above = TextStyle::from(("sans-serif", 13).into_font()).color(&red).pos(Pos::new(HPos::Right, VPos::Bottom));
            chart.draw_series([EmptyElement::at((x1, RMSE_TARGET)) + Text::new("2/255", (-6, -4), above)]).map_err(err)?;

            // Series: (method, layout) in order of appearance, points in tessellation order.
            let mut series: Vec<(String, String)> = Vec::new();
            for r in &points {
                let key = (r.method.clone(), format!("{}/{}", r.position_encoding, r.normal_encoding));
                if !series.contains(&key) {
                    series.push(key);
                }
            }
            for (method, layout) in &series {
                let layout_index = series.iter().filter(|(m, _)| m == method).position(|(_, l)| l == layout).unwrap_or(0);
                let c = color(method, layout_index);
                let mut pts: Vec<&Row> = points
                    .iter()
                    .copied()
                    .filter(|r| &r.method == method && format!("{}/{}", r.position_encoding, r.normal_encoding) == *layout)
                    .collect();
                pts.sort_by_key(|r| r.segments);
                let xy: Vec<(f64, f64)> =
                    pts.iter().map(|r| (r.frame_ms, r.rmse)).filter(|p| finite(p.0) && finite(p.1)).collect();
                let label = if layout == "n/a/n/a" {
                    display_method(method)
                } else {
                    format!("{} (G-buffer {layout})", display_method(method))
                };
                let anno = chart.draw_series(LineSeries::new(xy.clone(), c.stroke_width(1))).map_err(err)?;
                legend_marker(anno.label(label), method, c);
                draw_markers(&mut chart, method, &xy, c)?;
                // Segment counts on the first series of each method only (the others sit close by).
                if layout_index == 0 {
                    let style = TextStyle::from(("sans-serif", 12).into_font()).color(&c);
                    chart
                        .draw_series(pts.iter().filter(|r| finite(r.frame_ms) && finite(r.rmse)).map(|r| {
                            EmptyElement::at((r.frame_ms, r.rmse)) + Text::new(r.segments.to_string(), (5, 3), style.clone())
                        }))
                        .map_err(err)?;
                }
            }

            let xy: Vec<(f64, f64)> = points.iter().map(|r| (r.frame_ms, r.rmse)).collect();
            let front: Vec<(f64, f64)> = pareto_front(&xy).into_iter().map(|i| xy[i]).collect();
            chart
                .draw_series(DashedLineSeries::new(front.clone(), 6, 4, BLACK.stroke_width(2)))
                .map_err(err)?
                .label("Pareto front (nothing both faster and more accurate)")
                .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK.stroke_width(2)));
            chart.draw_series(front.iter().map(|&p| Circle::new(p, 8, BLACK.stroke_width(1)))).map_err(err)?;

            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::LowerLeft)
                .background_style(WHITE.mix(0.85))
                .border_style(RGBColor(160, 160, 160))
                .label_font(("sans-serif", 13))
                .draw()
                .map_err(err)?;
        }
    }
    Ok(())
}

fn display_method(m: &str) -> String {
    match m {
        "flat" => "flat".into(),
        "gouraud" => "Gouraud".into(),
        "phong" => "Phong".into(),
        other => other.into(),
    }
}

/// Log-axis tick labels only at 1, 2 and 5 × 10^k (the other ticks keep their grid line): dense
/// enough to read values off, sparse enough not to overlap.
fn round_label(v: f64) -> String {
    if !(v.is_finite() && v > 0.0) {
        return String::new();
    }
    let mantissa = v / 10f64.powf(v.log10().floor());
    if [1.0, 2.0, 5.0, 10.0].iter().any(|m| (mantissa - m).abs() < 0.02 * m) {
        sig(v)
    } else {
        String::new()
    }
}

/// A number with at most 3 significant digits and no trailing zeros.
fn sig(v: f64) -> String {
    let digits = (2 - v.abs().log10().floor() as i32).max(0) as usize;
    let s = format!("{v:.digits$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}
