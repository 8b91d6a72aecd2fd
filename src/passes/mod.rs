//! One file per pass, named like its GLSL: each creates its pipeline and records its commands.

pub mod gbuffer;
pub mod lighting;
pub mod raster_color;
pub mod readback;
pub mod surface_lighting;
pub mod tile_culling;
