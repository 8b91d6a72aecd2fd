//! `illume render`: one scene, one image.

use super::{named, DeviceArgs, ForceArg, SceneArgs};
use illume::options::{Named, Shading};
use illume::output::{self, Transfer};
use illume::GpuScene;
use std::path::PathBuf;
use std::time::Instant;

#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    scene: SceneArgs,
    /// Output image (.png: 8-bit, .exr: float32 linear)
    #[arg(short, long)]
    output: PathBuf,
    /// PNG encoding (EXR is always linear)
    #[arg(long, value_parser = named::<Transfer>(), default_value = Transfer::default().name())]
    transfer: Transfer,
    /// Print which shading method each mesh gets and why (--shading auto decides per mesh)
    #[arg(long)]
    explain: bool,
    #[command(flatten)]
    force: ForceArg,
    /// PNG compression
    #[arg(long, value_parser = named::<output::PngCompression>(), default_value = output::PngCompression::Default.name())]
    png_compression: output::PngCompression,
    /// EXR compression (every choice lossless)
    #[arg(long, value_parser = named::<output::ExrCompression>(), default_value = output::ExrCompression::default().name())]
    exr_compression: output::ExrCompression,
    /// Also write the camera the image was rendered through as JSON beside the output (NAME.json:
    /// K, camera_to_world, world_to_camera and their OpenCV-axes forms, projection, near, far, size)
    #[arg(long)]
    camera_json: bool,
    #[command(flatten)]
    device: DeviceArgs,
}

pub fn run(a: Args) -> anyhow::Result<()> {
    let start = Instant::now();
    let scene_path = a.scene.path();
    let inputs = [scene_path.as_path()];
    let write_options = output::WriteOptions {
        replace: a.force.replace(),
        inputs: &inputs,
        png: a.png_compression,
        exr: a.exr_compression,
        exposure: a.scene.lighting.exposure,
    };
    // Before any loading or rendering: a refused output (or a missing folder) costs nothing.
    output::check_target(&a.output, &write_options)?;
    let camera_json = a.camera_json.then(|| a.output.with_extension("json"));
    if let Some(path) = &camera_json {
        output::check_path(path, &write_options.policy())?;
    }
    let mut options = a.scene.options()?;
    // Bad lighting or camera flags, or a bad device profile, fail before the scene is read.
    a.scene.lighting.overrides()?;
    let device_profile = a.device.profile()?;
    let (scene, view) = a.scene.load()?;
    if let Some(warning) = illume::auto::unapplied_inputs(&scene, &options.shading) {
        eprintln!("illume: warning: {}", illume::scene::printable(&warning));
    }
    let ctx = a.device.context_as(device_profile)?;
    let gpu = GpuScene::new(&ctx, &scene)?;
    for warning in gpu.warnings() {
        eprintln!("illume: warning: {}", illume::scene::printable(warning));
    }
    match options.shading {
        Shading::Auto { tolerance } => {
            let choices = illume::auto::choose(&scene, &gpu.meshes, &view, options.specular, tolerance);
            if a.explain {
                for c in &choices {
                    println!("{:40} {:8} {}", c.mesh, c.method.name(), c.reason);
                }
            }
            options.shading = Shading::Plan(choices.into_iter().map(|c| c.method).collect());
        }
        Shading::All(method) if a.explain => {
            println!("every mesh: {} (chosen with --shading; --shading auto decides per mesh)", method.name())
        }
        _ => {}
    }
    let image = ctx.render(&scene, &gpu, &view, &options)?;
    // Before the write: an image whose frame drew validation messages is not written.
    super::check_validation(&ctx)?;
    match &camera_json {
        None => output::write_with(&a.output, image.width, image.height, &image.pixels, a.transfer, &write_options)?,
        // Both files or neither: each is staged beside its place, then both are renamed.
        Some(path) => {
            let bytes = output::encode_for(&a.output, image.width, image.height, &image.pixels, a.transfer, &write_options)?;
            let json = serde_json::to_vec_pretty(&view.metadata())?;
            let staged = vec![
                output::stage_bytes(&a.output, &bytes, &write_options.policy())?,
                output::stage_bytes(path, &json, &write_options.policy())?,
            ];
            output::commit_all(staged)?;
        }
    }
    let passes: Vec<String> = image.passes.iter().map(|p| format!("{} {:.2} ms", p.name, p.ms)).collect();
    eprintln!(
        "illume: wrote {} ({}×{}, {} triangles, {} lights, {}) on {} in {:.0} ms [GPU: {}]",
        illume::error::shown(&a.output),
        image.width,
        image.height,
        scene.triangle_count(),
        scene.lights.len(),
        a.scene.render.shading,
        ctx.device.info.name,
        start.elapsed().as_secs_f64() * 1e3,
        passes.join(", ")
    );
    Ok(())
}
