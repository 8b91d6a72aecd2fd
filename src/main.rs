//! The `illume` command line.

use anyhow::Context as _;
use clap::{Parser, Subcommand};
use illume::camera::View;
use illume::output::{self, Transfer};
use illume::vulkan::DeviceSelector;
use illume::{ContextOptions, GpuScene, RenderOptions, SpecularModel};
use std::path::PathBuf;
use std::time::Instant;

#[derive(Parser)]
#[command(name = "illume", version, about = "Headless Vulkan deferred shading engine (raw ash, lavapipe-friendly)")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(clap::Args)]
struct DeviceArgs {
    /// Vulkan device: index or name substring (default: a hardware GPU if present, else lavapipe)
    #[arg(long)]
    device: Option<String>,
    /// Enable the Khronos validation layer (also ILLUME_VALIDATION=1)
    #[arg(long)]
    validation: bool,
}

#[derive(Subcommand)]
enum Command {
    /// Render a glTF scene to PNG or EXR
    Render {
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
        /// PNG encoding (EXR is always linear)
        #[arg(long, value_enum, default_value_t = Transfer::Srgb)]
        transfer: Transfer,
        #[command(flatten)]
        device: DeviceArgs,
    },
    /// List Vulkan devices and the limits and features illume relies on
    Info {
        /// Print JSON instead of text
        #[arg(long)]
        json: bool,
        #[arg(long)]
        validation: bool,
    },
}

fn main() {
    env_logger::Builder::from_env(env_logger::Env::default().default_filter_or("warn")).init();
    if let Err(e) = run(Cli::parse()) {
        // One line: the chain of causes joined, so scripts can grep it.
        eprintln!("illume: {}", format!("{e:#}").replace('\n', " "));
        std::process::exit(1);
    }
}

fn default_scene() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("assets/default.gltf")
}

fn context(device: &DeviceArgs) -> anyhow::Result<illume::Context> {
    Ok(illume::Context::new(&ContextOptions {
        validation: device.validation,
        device: device.device.as_deref().map(DeviceSelector::parse).unwrap_or_default(),
    })?)
}

fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Render { scene, output: out, width, height, camera, specular, transfer, device } => {
            let start = Instant::now();
            // Check what needs no device first, so bad arguments fail fast.
            output::format_of(&out)?;
            let options = RenderOptions { width, height, specular, ..Default::default() };
            options.validate(illume::options::MAX_SIDE)?;
            let path = scene.unwrap_or_else(default_scene);
            let scene = illume::scene::load(&path)?;
            let camera = illume::choose_camera(&scene, camera.as_deref())?;
            let ctx = context(&device)?;
            let gpu = GpuScene::new(&ctx, &scene)?;
            let view = View::new(&camera, width, height);
            let image = ctx.render(&scene, &gpu, &view, &options)?;
            output::write(&out, width, height, &image.pixels, transfer)?;
            let passes: Vec<String> = image.pass_ms.iter().map(|(n, ms)| format!("{n} {ms:.2} ms")).collect();
            eprintln!(
                "illume: {} ({}×{}, {} triangles, {} lights) on {} in {:.0} ms [{}]",
                out.display(),
                width,
                height,
                scene.triangle_count(),
                scene.lights.len(),
                ctx.device.info.name,
                start.elapsed().as_secs_f64() * 1e3,
                passes.join(", ")
            );
            Ok(())
        }
        Command::Info { json, validation } => {
            let instance = illume::vulkan::Instance::new(validation)?;
            let devices: Vec<_> = illume::vulkan::device::enumerate(&instance)?.into_iter().map(|(_, i)| i).collect();
            if json {
                println!("{}", serde_json::to_string_pretty(&devices).context("serialising device info")?);
            } else {
                if devices.is_empty() {
                    println!("no Vulkan devices (install mesa-vulkan-drivers for lavapipe)");
                }
                for d in &devices {
                    println!("[{}] {} ({}), Vulkan {}, driver {}", d.index, d.name, d.device_type, d.api_version, d.driver);
                    println!("    usable: {}", d.unusable.as_deref().map(|w| format!("no, {w}")).unwrap_or("yes".into()));
                    println!("    dynamic rendering {}, synchronization2 {}, pipeline statistics {}", d.dynamic_rendering, d.synchronization2, d.pipeline_statistics_query);
                    println!("    storage images: extended formats {}, read without format {}", d.storage_image_extended_formats, d.storage_image_read_without_format);
                    println!("    timestamps: period {} ns, {} valid bits; subgroup size {}", d.timestamp_period_ns, d.timestamp_valid_bits, d.subgroup_size);
                    println!("    max image 2D {}, compute workgroup invocations {}, shared memory {} B, storage buffer range {} B, push constants {} B",
                        d.max_image_dimension_2d, d.max_compute_workgroup_invocations, d.max_compute_shared_memory, d.max_storage_buffer_range, d.max_push_constants_size);
                }
            }
            Ok(())
        }
    }
}
