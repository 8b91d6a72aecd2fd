//! `illume info`: the Vulkan devices, and the limits and features the engine relies on.

use anyhow::Context as _;

#[derive(clap::Args)]
pub struct Args {
    /// Print JSON instead of text
    #[arg(long)]
    json: bool,
    /// Enable the validation layer while querying
    #[arg(long)]
    validation: bool,
}

pub fn run(a: Args) -> anyhow::Result<()> {
    let instance = illume::vulkan::Instance::new(a.validation).map_err(super::with_driver_hint)?;
    let devices: Vec<_> = illume::vulkan::device::enumerate(&instance)?.into_iter().map(|(_, i)| i).collect();
    if a.json {
        println!("{}", serde_json::to_string_pretty(&devices).context("serialising device info")?);
        return Ok(());
    }
    if devices.is_empty() {
        println!("no Vulkan devices (install mesa-vulkan-drivers for lavapipe)");
    }
    for d in &devices {
        println!("[{}] {} ({}), Vulkan {}, driver {}", d.index, d.name, d.device_type, d.api_version, d.driver);
        println!("    usable: {}", d.unusable.as_deref().map(|w| format!("no, {w}")).unwrap_or("yes".into()));
        println!(
            "    dynamic rendering {}, synchronization2 {}, pipeline statistics {}, geometry shader (flat shading) {}",
            d.dynamic_rendering, d.synchronization2, d.pipeline_statistics_query, d.geometry_shader
        );
        println!(
            "    storage images: extended formats {}, read without format {}",
            d.storage_image_extended_formats, d.storage_image_read_without_format
        );
        println!(
            "    timestamps: period {} ns, {} valid bits; subgroup size {}",
            d.timestamp_period_ns, d.timestamp_valid_bits, d.subgroup_size
        );
        println!(
            "    max image 2D {}, compute workgroup invocations {}, shared memory {} B, storage buffer range {} B, push constants {} B",
            d.max_image_dimension_2d, d.max_compute_workgroup_invocations, d.max_compute_shared_memory, d.max_storage_buffer_range, d.max_push_constants_size
        );
    }
    Ok(())
}
