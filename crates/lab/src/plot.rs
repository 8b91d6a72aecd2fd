//! The font the charts' PNGs are drawn with: DejaVu Sans (assets/fonts/, with its licence), compiled
//! in and registered with plotters' ab_glyph backend, so no system font library is needed. SVGs keep
//! their text as text.

use plotters::style::FontStyle;

const FONT: &[u8] = include_bytes!(concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/fonts/DejaVuSans.ttf"));

/// Registers the font as "sans-serif" (once per process).
pub fn register() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    // The font is compiled in and known to parse; a failure would only lose the PNG's text.
    ONCE.call_once(|| {
        if plotters::style::register_font("sans-serif", FontStyle::Normal, FONT).is_err() {
            log::warn!("the embedded chart font did not parse; PNG text will be missing");
        }
    });
}
