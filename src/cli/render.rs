//! `illume render`: one scene, one image.

use super::{default_scene, DeviceArgs};
use illume::camera::View;
use illume::options::ShadingMethod;
use illume::output::{self, Transfer};
use illume::{GpuScene, RenderOptions, SpecularModel};
use std::path::PathBuf;
use std::time::Instant;

#[derive(clap::Args)]
pub struct Args {
    /// glTF 2.0 scene (.gltf or .glb); without it, the default scene in assets/
    scene: Option<PathBuf>,
    /// Output image (.png: 8-bit, .exr: float32 linear)
    #[arg(short, long)]
    output: PathBuf,
    #[arg(long, default_value_t = 1280)]
    width: u32,
    #[arg(long, default_value_t = 720)]
    height: u32,
    /// Camera index or name (default: the scene's first camera, else one framing the scene)
    #[arg(long)]
    camera: Option<String>,
    #[arg(long, value_enum, default_value_t = SpecularModel::BlinnPhong)]
    specular: SpecularModel,
    /// Polygon shading method (forward: per-fragment lighting in one pass, a benchmark baseline)
    #[arg(long, value_enum, default_value_t = ShadingMethod::Phong)]
    shading: ShadingMethod,
    /// PNG encoding (EXR is always linear)
    #[arg(long, value_enum, default_value_t = Transfer::Srgb)]
    transfer: Transfer,
    #[command(flatten)]
    device: DeviceArgs,
}

pub fn run(a: Args) -> anyhow::Result<()> {
    let start = Instant::now();
    // Check what needs no device first, so bad arguments fail fast.
    output::format_of(&a.output)?;
    let options = RenderOptions { width: a.width, height: a.height, specular: a.specular, shading: a.shading, ..Default::default() };
    options.validate(illume::options::MAX_SIDE)?;
    let path = a.scene.unwrap_or_else(default_scene);
    let scene = illume::scene::load(&path)?;
    let camera = illume::choose_camera(&scene, a.camera.as_deref())?;
    let ctx = a.device.context()?;
    let gpu = GpuScene::new(&ctx, &scene)?;
    let view = View::new(&camera, a.width, a.height);
    let image = ctx.render(&scene, &gpu, &view, &options)?;
    output::write(&a.output, a.width, a.height, &image.pixels, a.transfer)?;
    let passes: Vec<String> = image.pass_ms.iter().map(|(n, ms)| format!("{n} {ms:.2} ms")).collect();
    eprintln!(
        "illume: wrote {} ({}×{}, {} triangles, {} lights, {:?}) on {} in {:.0} ms [GPU: {}]",
        a.output.display(),
        a.width,
        a.height,
        scene.triangle_count(),
        scene.lights.len(),
        a.shading,
        ctx.device.info.name,
        start.elapsed().as_secs_f64() * 1e3,
        passes.join(", ")
    );
    Ok(())
}
