//! Arguments shared by every subcommand that renders a scene: what to render and how.

use super::{named, named::shading, ShadingArg};
use illume::camera::View;
use illume::gbuffer_layout::{GBufferLayout, NormalEncoding, PositionEncoding};
use illume::options::{Culling, Named, Shading, Specialization};
use illume::scene::{ImagePolicy, LoadOptions, PathPolicy};
use illume::{RenderOptions, Scene, SpecularModel};
use std::path::PathBuf;

#[derive(clap::Args, Clone, Debug)]
pub struct SceneArgs {
    /// glTF 2.0 scene (.gltf or .glb); without it, the default scene in assets/
    pub scene: Option<PathBuf>,
    #[arg(long, default_value_t = 1280)]
    pub width: u32,
    #[arg(long, default_value_t = 720)]
    pub height: u32,
    /// Camera index or name (default: the scene's first camera, else one framing the scene)
    #[arg(long)]
    pub camera: Option<String>,
    /// Specular term of the lighting equation
    #[arg(long, value_parser = named::<SpecularModel>(), default_value = SpecularModel::default().name())]
    pub specular: SpecularModel,
    /// Polygon shading method (forward: per-fragment lighting in one pass, a benchmark baseline)
    #[arg(long, value_parser = shading(), default_value = "phong")]
    pub shading: ShadingArg,
    /// G-buffer position encoding (camera-relative)
    #[arg(long, value_parser = named::<PositionEncoding>(), default_value = PositionEncoding::default().name())]
    pub gbuffer_position: PositionEncoding,
    /// G-buffer normal encoding
    #[arg(long, value_parser = named::<NormalEncoding>(), default_value = NormalEncoding::default().name())]
    pub gbuffer_normal: NormalEncoding,
    /// --shading auto: the largest estimated error accepted for a cheaper method, in 1/255 units
    #[arg(long, default_value_t = Shading::DEFAULT_TOLERANCE)]
    pub tolerance: f64,
    /// Turn tiled light culling off (every light for every pixel)
    #[arg(long)]
    pub no_culling: bool,
    /// Build the tiles' light lists in the lighting pass's shared memory, not in the tile culling pass
    #[arg(long)]
    pub culling_in_pass: bool,
    /// Use one general pipeline instead of one specialised to the scene's light features
    #[arg(long)]
    pub no_specialize: bool,
    /// Let buffer URIs name files outside the scene's folder (absolute paths, file: URIs, '..',
    /// symbolic links out of it)
    #[arg(long)]
    pub allow_outside_paths: bool,
    /// Largest scene file and buffer read, in bytes (suffixes K, M, G: powers of 1024)
    #[arg(long, value_parser = byte_size, default_value = "2G")]
    pub max_file_size: u64,
    /// A texture whose image illume cannot use (KTX2, WebP, none, a missing file) is an error, not a
    /// warning with the material's factors used instead
    #[arg(long)]
    pub strict: bool,
}

/// "2G", "512M", "64K" or a plain number of bytes.
pub(super) fn byte_size(s: &str) -> Result<u64, String> {
    let (digits, shift) = match s.strip_suffix(['K', 'k']) {
        Some(d) => (d, 10),
        None => match s.strip_suffix('M') {
            Some(d) => (d, 20),
            None => match s.strip_suffix('G') {
                Some(d) => (d, 30),
                None => (s, 0),
            },
        },
    };
    digits
        .parse::<u64>()
        .ok()
        .and_then(|n| n.checked_mul(1 << shift))
        .ok_or_else(|| "expected a number of bytes, optionally with K, M or G".into())
}

impl SceneArgs {
    pub fn options(&self) -> anyhow::Result<RenderOptions> {
        anyhow::ensure!(!(self.no_culling && self.culling_in_pass), "--no-culling and --culling-in-pass contradict each other");
        let options = RenderOptions {
            specular: self.specular,
            shading: self.shading.shading(self.tolerance),
            layout: GBufferLayout { position: self.gbuffer_position, normal: self.gbuffer_normal },
            culling: match (self.no_culling, self.culling_in_pass) {
                (true, _) => Culling::Off,
                (false, true) => Culling::InPass,
                (false, false) => Culling::TilePass,
            },
            specialization: if self.no_specialize { Specialization::NONE } else { Specialization::ALL },
            read_gbuffer: false,
        };
        anyhow::ensure!(
            self.tolerance.is_finite() && self.tolerance >= 0.0,
            "--tolerance {} must be a finite number >= 0",
            self.tolerance
        );
        // Checked before any file or device is touched, so bad arguments fail fast.
        illume::options::check_size(self.width, self.height, illume::options::MAX_SIDE)?;
        Ok(options)
    }

    /// The scene file (the default scene without one).
    pub fn path(&self) -> PathBuf {
        self.scene.clone().unwrap_or_else(super::default_scene)
    }

    /// Loads the scene under the path policy and size cap, and resolves the camera for the image
    /// size; a view the GPU cannot render faithfully is an error.
    pub fn load(&self) -> anyhow::Result<(Scene, View)> {
        let options = load_options(self.allow_outside_paths, self.max_file_size, self.strict);
        let scene = illume::scene::load_with(&self.path(), &options)?;
        for warning in &scene.warnings {
            eprintln!("illume: warning: {warning}");
        }
        let camera = illume::choose_camera(&scene, self.camera.as_deref())?;
        let view = View::new(&camera, self.width, self.height);
        view.check_range(&scene)?;
        Ok((scene, view))
    }
}

/// The engine's load options from the flags that set them (`render`, `inspect`, ...).
pub(super) fn load_options(allow_outside_paths: bool, max_file_size: u64, strict: bool) -> LoadOptions {
    LoadOptions {
        paths: if allow_outside_paths { PathPolicy::Anywhere } else { PathPolicy::SceneFolder },
        max_file_size,
        images: if strict { ImagePolicy::Strict } else { ImagePolicy::Fallback },
    }
}
