//! Measuring images: error metrics against the f64 truth, shared by the chart, the stability suite
//! and the tests.

pub mod chart;
pub mod font;
pub mod metrics;
