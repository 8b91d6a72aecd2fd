//! Arguments shared by every subcommand that renders a scene: what to render and how.

use illume::camera::View;
use illume::gbuffer_layout::{GBufferLayout, NormalEncoding, PositionEncoding};
use illume::options::ShadingMethod;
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
    #[arg(long, value_enum, default_value_t = SpecularModel::BlinnPhong)]
    pub specular: SpecularModel,
    /// Polygon shading method (forward: per-fragment lighting in one pass, a benchmark baseline)
    #[arg(long, value_enum, default_value_t = ShadingMethod::Phong)]
    pub shading: ShadingMethod,
    /// G-buffer position encoding (camera-relative)
    #[arg(long, value_enum, default_value_t = PositionEncoding::default())]
    pub gbuffer_position: PositionEncoding,
    /// G-buffer normal encoding
    #[arg(long, value_enum, default_value_t = NormalEncoding::default())]
    pub gbuffer_normal: NormalEncoding,
    /// --shading auto: the largest estimated error accepted for a cheaper method, in 1/255 units
    #[arg(long, default_value_t = 2.0)]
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
}

impl SceneArgs {
    pub fn options(&self) -> anyhow::Result<RenderOptions> {
        let options = RenderOptions {
            width: self.width,
            height: self.height,
            specular: self.specular,
            shading: self.shading,
            layout: GBufferLayout { position: self.gbuffer_position, normal: self.gbuffer_normal },
            culling: !self.no_culling,
            culling_in_pass: self.culling_in_pass,
            specialize: !self.no_specialize,
            tolerance: self.tolerance,
            plan: None,
            read_gbuffer: false,
        };
        anyhow::ensure!(self.tolerance.is_finite() && self.tolerance >= 0.0, "--tolerance {} must be a finite number >= 0", self.tolerance);
        // Checked before any file or device is touched, so bad arguments fail fast.
        options.validate(illume::options::MAX_SIDE)?;
        Ok(options)
    }

    /// Loads the scene and resolves the camera for the image size.
    pub fn load(&self) -> anyhow::Result<(Scene, View)> {
        let path = self.scene.clone().unwrap_or_else(super::default_scene);
        let scene = illume::scene::load(&path)?;
        let camera = illume::choose_camera(&scene, self.camera.as_deref())?;
        let view = View::new(&camera, self.width, self.height);
        Ok((scene, view))
    }
}
