//! Writing figures, shared by the chart and the benchmark plot: a figure draws itself once on any
//! plotters backend, and [`write_svg`] and [`write_png`] put that drawing in a file. SVGs keep their
//! text as text; PNGs rasterise it with DejaVu Sans (assets/fonts/, with its licence), compiled in
//! and registered with plotters' ab_glyph backend, so no system font library is needed.

use illume::output::Policy;
use illume::{Error, Result};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::FontStyle;
use std::path::Path;

const FONT: &[u8] = include_bytes!(concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/fonts/DejaVuSans.ttf"));

/// A drawing that can go to any plotters backend.
pub trait Figure {
    /// Width and height in pixels.
    fn size(&self) -> (u32, u32);
    /// Draws everything on `root` (the writer presents it); errors are messages ([`draw_error`]).
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> std::result::Result<(), String>;
}

/// A plotters drawing error as the message a [`Figure`] returns.
pub fn draw_error<E: std::error::Error + Send + Sync>(e: DrawingAreaErrorKind<E>) -> String {
    e.to_string()
}

/// Registers the font as "sans-serif" (once per process).
fn register_font() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    // The font is compiled in and known to parse; a failure would only lose the PNG's text.
    ONCE.call_once(|| {
        if plotters::style::register_font("sans-serif", FontStyle::Normal, FONT).is_err() {
            log::warn!("the embedded chart font did not parse; PNG text will be missing");
        }
    });
}

fn output_error(path: &Path, message: impl Into<String>) -> Error {
    Error::Output { path: path.to_path_buf(), message: message.into() }
}

/// Draws `figure` as SVG and writes it to `path` under `policy`.
pub fn write_svg(path: &Path, figure: &impl Figure, policy: &Policy<'_>) -> Result<()> {
    register_font();
    let mut text = String::new();
    {
        let root = SVGBackend::with_string(&mut text, figure.size()).into_drawing_area();
        figure.draw(&root).and_then(|_| root.present().map_err(draw_error)).map_err(|m| output_error(path, m))?;
    }
    crate::out_file::write(path, text.as_bytes(), policy)
}

/// Draws `figure` as a PNG and writes it to `path` under `policy`.
pub fn write_png(path: &Path, figure: &impl Figure, policy: &Policy<'_>) -> Result<()> {
    register_font();
    let (w, h) = figure.size();
    let mut buffer = vec![0u8; (w * h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buffer, (w, h)).into_drawing_area();
        figure.draw(&root).and_then(|_| root.present().map_err(draw_error)).map_err(|m| output_error(path, m))?;
    }
    let mut png = std::io::Cursor::new(Vec::new());
    image::RgbImage::from_raw(w, h, buffer)
        .ok_or_else(|| output_error(path, "the figure's buffer has the wrong size"))?
        .write_to(&mut png, image::ImageFormat::Png)
        .map_err(|e| output_error(path, e.to_string()))?;
    crate::out_file::write(path, &png.into_inner(), policy)
}
