//! What a caller chooses per render.

use crate::gbuffer_layout::GBufferLayout;

/// The specular term of the lighting equation.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, clap::ValueEnum, serde::Serialize)]
pub enum SpecularModel {
    /// (N·H)^n with H = normalize(L + V) (Blinn 1977). The default.
    #[default]
    BlinnPhong,
    /// (V·R)^n with R = 2(L·N)N − L (Phong 1975).
    Phong,
}

impl SpecularModel {
    /// The value of the SPECULAR_MODEL specialisation constant (constant_id 0).
    pub fn spec_constant(self) -> u32 {
        match self {
            SpecularModel::BlinnPhong => 0,
            SpecularModel::Phong => 1,
        }
    }
}

/// Where the lighting equation is evaluated (the polygon shading method).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, clap::ValueEnum, serde::Serialize)]
pub enum ShadingMethod {
    /// Once per triangle, at its centroid with its face normal; one colour per polygon.
    Flat,
    /// At every vertex (compute pass), colours interpolated by the rasteriser (Gouraud 1971).
    Gouraud,
    /// Per pixel from interpolated, renormalised normals via the G-buffer (Phong 1975). The default.
    #[default]
    Phong,
    /// Per pixel in the fragment shader of a single forward pass (a baseline for benchmarks).
    Forward,
    /// Per mesh, the cheapest of flat, Gouraud and Phong whose estimated error is under the tolerance.
    Auto,
}

impl ShadingMethod {
    /// The METHOD macro value of the raster_color / surface_lighting shader variants.
    pub fn shader_variant(self) -> &'static str {
        match self {
            ShadingMethod::Flat => "m0",
            ShadingMethod::Gouraud => "m1",
            ShadingMethod::Forward => "m2",
            ShadingMethod::Phong | ShadingMethod::Auto => "deferred",
        }
    }
}

/// Largest image side accepted (lavapipe's maxImageDimension2D is 16384; the renderer also checks the
/// device limit).
pub const MAX_SIDE: u32 = 16384;

#[derive(Clone, Debug)]
pub struct RenderOptions {
    pub width: u32,
    pub height: u32,
    pub specular: SpecularModel,
    pub shading: ShadingMethod,
    pub layout: GBufferLayout,
    /// Tiled light culling in the lighting pass (off = every light for every pixel).
    pub culling: bool,
    /// With culling: build the tiles' light lists in the lighting pass's shared memory instead of
    /// in the tile culling pass (slower on lavapipe; kept for comparison).
    pub culling_in_pass: bool,
    /// Specialise pipelines to the features the scene uses (off = one pipeline for every scene).
    pub specialize: bool,
    /// `--shading auto`'s tolerance, in units of 1/255 (linear).
    pub tolerance: f64,
    /// An explicit method per mesh (Scene::meshes order); overrides `shading`.
    pub plan: Option<Vec<ShadingMethod>>,
    /// Also read the G-buffer back (tests, debugging).
    pub read_gbuffer: bool,
}

impl Default for RenderOptions {
    fn default() -> Self {
        RenderOptions { width: 1280, height: 720, specular: SpecularModel::default(), shading: ShadingMethod::default(), layout: GBufferLayout::default(), culling: true, culling_in_pass: false, specialize: true, tolerance: 2.0, plan: None, read_gbuffer: false }
    }
}

impl RenderOptions {
    pub fn validate(&self, max_side: u32) -> crate::error::Result<()> {
        let max = max_side.min(MAX_SIDE);
        if self.width == 0 || self.height == 0 {
            return Err(crate::error::Error::Options(format!("resolution {}×{} has a zero side", self.width, self.height)));
        }
        if self.width > max || self.height > max {
            return Err(crate::error::Error::Options(format!(
                "resolution {}×{} exceeds the device's maximum image side {max}",
                self.width, self.height
            )));
        }
        Ok(())
    }
}
