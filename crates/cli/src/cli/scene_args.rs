//! Arguments shared by every subcommand that renders a scene: what to render and how.

use super::{named, named::shading, ShadingArg};
use illume::camera::View;
use illume::gbuffer_layout::{GBufferLayout, NormalEncoding, PositionEncoding};
use illume::options::{Culling, Named, Shading, Specialization};
use illume::scene::{AnimationSelection, ImagePolicy, LoadOptions, PathPolicy, SceneTime};
use illume::{RenderOptions, Scene, SpecularModel};
use std::path::PathBuf;

#[derive(clap::Args, Clone, Debug)]
pub struct SceneArgs {
    /// glTF 2.0 scene (.gltf or .glb); without it, the default scene in assets/
    pub scene: Option<PathBuf>,
    #[command(flatten)]
    pub render: RenderArgs,
    #[command(flatten)]
    pub lighting: super::LightingArgs,
}

/// How to render a scene: the flags `render` and `profile` share, and `batch` takes as every job's
/// defaults.
#[derive(clap::Args, Clone, Debug)]
pub struct RenderArgs {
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
    #[command(flatten)]
    pub budgets: BudgetArgs,
    /// Draw the scene at this time of its animations, in seconds (skins and morph targets applied;
    /// before the first key the first value holds, after the last the last); without it, the rest pose
    #[arg(long, value_name = "SECONDS", value_parser = seconds)]
    pub time: Option<f64>,
    /// The animation --time samples, by index or name (default: all of them together)
    #[arg(long, value_name = "NAME|INDEX", requires = "time")]
    pub animation: Option<String>,
}

/// The scene's memory budgets, checked before any pixel is decoded or mesh copied (`render`,
/// `profile`, `batch`, `inspect`).
#[derive(clap::Args, Clone, Copy, Debug)]
pub struct BudgetArgs {
    /// The texture budget: most pixels the scene's textures may decode to, over all its images
    /// (suffixes K, M, G: powers of 1024; the default, 256M, is 1 GiB of RGBA8)
    #[arg(long, value_name = "PIXELS", value_parser = count, default_value = "256M")]
    pub max_texture_pixels: u64,
    /// The triangle budget: most triangles, and most vertices, the scene's mesh instances may expand
    /// to (suffixes K, M, G: powers of 1024)
    #[arg(long, value_name = "TRIANGLES", value_parser = count, default_value = "32M")]
    pub max_triangles: u64,
}

impl BudgetArgs {
    /// `options` with these budgets.
    pub fn apply(self, options: LoadOptions) -> LoadOptions {
        LoadOptions { max_texture_pixels: self.max_texture_pixels, max_triangles: self.max_triangles, ..options }
    }
}

/// "256M", "32M", "4K" or a plain number.
fn count(s: &str) -> Result<u64, String> {
    byte_size(s).map_err(|_| "expected a number, optionally with K, M or G".into())
}

/// A time in seconds the animations can be sampled at (finite, >= 0).
fn seconds(s: &str) -> Result<f64, String> {
    let time = SceneTime {
        time: Some(s.parse::<f64>().map_err(|_| "expected a number of seconds".to_owned())?),
        ..SceneTime::default()
    };
    time.check().map(Option::unwrap_or_default)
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

impl RenderArgs {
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
            read_gbuffer: Default::default(),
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

    /// The path policy and size cap for reading scenes.
    pub fn load_options(&self) -> LoadOptions {
        LoadOptions {
            time: SceneTime {
                time: self.time,
                animation: self.animation.as_deref().map(AnimationSelection::parse).unwrap_or_default(),
            },
            ..load_options(self.allow_outside_paths, self.max_file_size, self.strict, self.budgets)
        }
    }
}

impl SceneArgs {
    pub fn options(&self) -> anyhow::Result<RenderOptions> {
        self.render.options()
    }

    /// The scene file (the default scene without one).
    pub fn path(&self) -> PathBuf {
        self.scene.clone().unwrap_or_else(super::default_scene)
    }

    /// Loads the scene under the path policy and size cap, and resolves the camera for the image
    /// size; a view the GPU cannot render faithfully is an error.
    pub fn load(&self) -> anyhow::Result<(Scene, View)> {
        let r = &self.render;
        let scene = illume::scene::load_with(&self.path(), &r.load_options())?;
        for warning in &scene.warnings {
            eprintln!("illume: warning: {}", illume::scene::printable(warning));
        }
        let camera = illume::choose_camera(&scene, r.camera.as_deref())?;
        let view = View::new(&camera, r.width, r.height);
        view.check_range(&scene)?;
        // The lights, ambient, background and camera the flags ask for (the default rig for a
        // scene without lights, said on stderr).
        super::lighting_args::apply(&self.lighting.overrides()?, scene, view)
    }
}

/// The engine's load options from the flags that set them (`render`, `inspect`, ...).
pub(super) fn load_options(allow_outside_paths: bool, max_file_size: u64, strict: bool, budgets: BudgetArgs) -> LoadOptions {
    budgets.apply(LoadOptions {
        paths: if allow_outside_paths { PathPolicy::Anywhere } else { PathPolicy::SceneFolder },
        max_file_size,
        images: if strict { ImagePolicy::Strict } else { ImagePolicy::Fallback },
        ..LoadOptions::default()
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_budget_flags_default_to_the_engines_budgets() {
        #[derive(clap::Parser)]
        struct Cli {
            #[command(flatten)]
            budgets: BudgetArgs,
        }
        let cli = <Cli as clap::Parser>::parse_from(["illume"]);
        assert_eq!(cli.budgets.max_texture_pixels, LoadOptions::DEFAULT_MAX_TEXTURE_PIXELS);
        assert_eq!(cli.budgets.max_triangles, LoadOptions::DEFAULT_MAX_TRIANGLES);
        let cli = <Cli as clap::Parser>::parse_from(["illume", "--max-texture-pixels", "1G", "--max-triangles", "1000"]);
        assert_eq!((cli.budgets.max_texture_pixels, cli.budgets.max_triangles), (1 << 30, 1000));
        assert!(<Cli as clap::Parser>::try_parse_from(["illume", "--max-triangles", "lots"]).is_err());
    }
}
