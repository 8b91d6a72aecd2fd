//! Performance benchmarks (`illume bench perf`): light-count, triangle-count and resolution scaling
//! of the deferred renderer with and without tiled culling, against a forward-shading baseline and a
//! CPU baseline. Timings are GPU timestamps (lavapipe: CPU nanoseconds); nothing here asserts a time.

pub mod auto;
pub mod batch;
pub mod cpu_baseline;
pub mod gbuffer;
pub mod perf;
pub mod plot;
pub mod tile_stats;
pub mod wall;
