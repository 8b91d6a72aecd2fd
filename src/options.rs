//! What a caller chooses per render. Every choice is a type: an enum where the values exclude each
//! other, a struct of independent switches where they do not. The image size is not here: it is
//! the [`View`](crate::camera::View)'s.

use crate::gbuffer_layout::GBufferLayout;

/// A choice made by name (a command-line flag, a job file's field): every value and its
/// kebab-case name, the same words everywhere.
pub trait Named: Copy + PartialEq + 'static {
    const ALL: &'static [Self];
    fn name(self) -> &'static str;
    /// One line on what the value means (for `--help`).
    fn help(self) -> &'static str;
    fn from_name(name: &str) -> Option<Self> {
        Self::ALL.iter().copied().find(|v| v.name() == name)
    }
}

/// The specular term of the lighting equation.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, serde::Serialize)]
pub enum SpecularModel {
    /// (N·H)^n with H = normalize(L + V) (Blinn 1977). The default.
    #[default]
    BlinnPhong,
    /// (V·R)^n with R = 2(L·N)N − L (Phong 1975).
    Phong,
}

impl Named for SpecularModel {
    const ALL: &'static [Self] = &[SpecularModel::BlinnPhong, SpecularModel::Phong];
    fn name(self) -> &'static str {
        match self {
            SpecularModel::BlinnPhong => "blinn-phong",
            SpecularModel::Phong => "phong",
        }
    }
    fn help(self) -> &'static str {
        match self {
            SpecularModel::BlinnPhong => "(N·H)^n, H = normalize(L + V) (Blinn 1977)",
            SpecularModel::Phong => "(V·R)^n, R = 2(L·N)N − L (Phong 1975)",
        }
    }
}

/// Where the lighting equation is evaluated for one mesh (the polygon shading method).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, serde::Serialize)]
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
}

impl Named for ShadingMethod {
    const ALL: &'static [Self] = &[ShadingMethod::Flat, ShadingMethod::Gouraud, ShadingMethod::Phong, ShadingMethod::Forward];
    fn name(self) -> &'static str {
        match self {
            ShadingMethod::Flat => "flat",
            ShadingMethod::Gouraud => "gouraud",
            ShadingMethod::Phong => "phong",
            ShadingMethod::Forward => "forward",
        }
    }
    fn help(self) -> &'static str {
        match self {
            ShadingMethod::Flat => "once per triangle, at its centroid with its face normal",
            ShadingMethod::Gouraud => "at every vertex, colours interpolated (Gouraud 1971)",
            ShadingMethod::Phong => "per pixel from interpolated normals, deferred (Phong 1975)",
            ShadingMethod::Forward => "per pixel in one forward pass (a benchmark baseline)",
        }
    }
}

/// Which method shades which mesh.
#[derive(Clone, Debug, PartialEq)]
pub enum Shading {
    /// Every mesh with one method.
    All(ShadingMethod),
    /// Per mesh, the cheapest of flat, Gouraud and Phong whose estimated error stays under
    /// `tolerance` (in units of 1/255, linear); see [`crate::auto`].
    Auto { tolerance: f64 },
    /// An explicit method per mesh, in [`Scene::meshes`](crate::Scene::meshes) order.
    Plan(Vec<ShadingMethod>),
}

impl Default for Shading {
    fn default() -> Self {
        Shading::All(ShadingMethod::default())
    }
}

impl Shading {
    /// `--shading auto`'s default tolerance: two 8-bit steps.
    pub const DEFAULT_TOLERANCE: f64 = 2.0;
}

/// How the lighting pass finds the lights that reach a pixel.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, serde::Serialize)]
pub enum Culling {
    /// Every light for every pixel.
    Off,
    /// Tiled: the tile culling pass lists each 16×16 tile's lights; the lighting pass loops over
    /// them. The default (used only above a few lights; see `passes::lighting::LightLoop`).
    #[default]
    TilePass,
    /// Tiled, with the lists built in the lighting pass's shared memory (slower on lavapipe; kept
    /// for comparison).
    InPass,
}

impl Named for Culling {
    const ALL: &'static [Self] = &[Culling::Off, Culling::TilePass, Culling::InPass];
    fn name(self) -> &'static str {
        match self {
            Culling::Off => "off",
            Culling::TilePass => "tile-pass",
            Culling::InPass => "in-pass",
        }
    }
    fn help(self) -> &'static str {
        match self {
            Culling::Off => "every light for every pixel",
            Culling::TilePass => "each tile's lights listed by the tile culling pass",
            Culling::InPass => "each tile's lights listed in the lighting pass's shared memory",
        }
    }
}

/// What the pipelines may be specialised to (each switch on by default). Off, each gives the
/// general path, which handles every scene; `Specialization::NONE` is one pipeline per pass for all.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize)]
pub struct Specialization {
    /// Compile only the light kinds, spot falloffs and attenuation forms the scene uses.
    pub scene_features: bool,
    /// Unroll the light loop for 1 to 8 lights (up to 64 without culling), each light's kind known at compile time.
    pub unrolled_lights: bool,
    /// Run the lighting pass only over the pixels the Phong meshes can cover.
    pub lit_rect: bool,
    /// Read materials from a uniform buffer where the scene has few enough.
    pub uniform_materials: bool,
    /// Read the lights from a uniform buffer where the scene has few enough.
    pub uniform_lights: bool,
}

impl Specialization {
    pub const ALL: Specialization = Specialization {
        scene_features: true,
        unrolled_lights: true,
        lit_rect: true,
        uniform_materials: true,
        uniform_lights: true,
    };
    pub const NONE: Specialization = Specialization {
        scene_features: false,
        unrolled_lights: false,
        lit_rect: false,
        uniform_materials: false,
        uniform_lights: false,
    };
}

impl Default for Specialization {
    fn default() -> Self {
        Specialization::ALL
    }
}

/// A largest image side, and whose it is: an error names the limit that refused a size.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SideLimit {
    /// illume's own ([`MAX_SIDE`]), known before any device is: the command line checks it before
    /// loading a scene.
    Illume(u32),
    /// The device's maxImageDimension2D.
    Device(u32),
}

impl SideLimit {
    /// The largest side in pixels.
    pub fn pixels(self) -> u32 {
        match self {
            SideLimit::Illume(max) | SideLimit::Device(max) => max,
        }
    }
}

/// illume's own largest image side, besides the device's (checked when a frame's images are made):
/// no larger frame has been rendered (lavapipe's limit is the same), and past it the tile lists,
/// which share one 64 MiB buffer, would hold fewer than 14 lights per tile.
pub const MAX_SIDE: SideLimit = SideLimit::Illume(16384);

#[derive(Clone, Debug, Default)]
pub struct RenderOptions {
    pub specular: SpecularModel,
    pub shading: Shading,
    pub layout: GBufferLayout,
    pub culling: Culling,
    pub specialization: Specialization,
    /// What to read back besides the lit image.
    pub read_gbuffer: GBufferRead,
}

/// What the host reads back besides the lit image.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum GBufferRead {
    #[default]
    Nothing,
    /// Positions, normals and material words (tests, debugging, AOVs).
    Surfaces,
    /// Those and each pixel's mesh primitive instance (the mesh AOV): the frame's targets need
    /// [`FrameTargets::with_mesh_ids`](crate::FrameTargets::with_mesh_ids).
    SurfacesAndMeshes,
}

/// Checks an image size against `limit`, naming it.
pub fn check_size(width: u32, height: u32, limit: SideLimit) -> crate::error::Result<()> {
    if width == 0 || height == 0 {
        return Err(crate::error::Error::Options(format!("resolution {width}×{height} has a zero side")));
    }
    let (max, whose) = match limit {
        SideLimit::Illume(max) => (max, "illume's maximum image side"),
        SideLimit::Device(max) => (max, "the device's maximum image side (maxImageDimension2D)"),
    };
    if width > max || height > max {
        return Err(crate::error::Error::Options(format!("resolution {width}×{height} exceeds {whose}, {max}")));
    }
    Ok(())
}
