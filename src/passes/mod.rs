//! One file per pass, named like its GLSL: each creates its pipeline and records its commands.

pub mod gbuffer;
pub mod lighting;
pub mod raster_color;
pub mod readback;
pub mod surface_lighting;
pub mod tile_culling;

/// The METHOD macro value of the raster_color / surface_lighting shader variants.
pub(crate) fn method_variant(method: crate::options::ShadingMethod) -> &'static str {
    use crate::options::ShadingMethod;
    match method {
        ShadingMethod::Flat => "m0",
        ShadingMethod::Gouraud => "m1",
        ShadingMethod::Forward => "m2",
        ShadingMethod::Phong => "deferred",
    }
}
