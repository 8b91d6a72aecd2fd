//! The speed-vs-accuracy chart and its font.

pub mod chart;
pub mod font;
