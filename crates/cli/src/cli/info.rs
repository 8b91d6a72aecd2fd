//! `illume info`: the Vulkan loader, its layers and driver manifests, and each device's limits,
//! features, memory and queue families — what a profiler needs to know about the machine.

use anyhow::Context as _;
use illume::error::shown;
use illume::scene::printable;
use illume::vulkan::device::{enumerate, DeviceInfo};
use illume::vulkan::report::{DeviceReport, DriverInUse, InstanceReport};
use illume::vulkan::{Device as VkDevice, DeviceProfile, DeviceSelector};
use std::sync::Arc;

#[derive(clap::Args)]
pub struct Args {
    /// Print JSON instead of text
    #[arg(long)]
    json: bool,
    /// Enable the validation layer while querying
    #[arg(long)]
    validation: bool,
    /// Show each device as this profile narrows it: `minimum` or a Khronos Vulkan Profiles file
    #[arg(long, value_name = "minimum|FILE.json", env = "ILLUME_DEVICE_PROFILE")]
    device_profile: Option<String>,
}

#[derive(serde::Serialize)]
struct Device {
    #[serde(flatten)]
    info: DeviceInfo,
    #[serde(flatten)]
    report: DeviceReport,
}

#[derive(serde::Serialize)]
struct Info {
    #[serde(flatten)]
    instance: InstanceReport,
    devices: Vec<Device>,
}

fn mib(bytes: u64) -> String {
    format!("{:.0} MiB", bytes as f64 / (1u64 << 20) as f64)
}

pub fn run(a: Args) -> anyhow::Result<()> {
    let instance = Arc::new(illume::vulkan::Instance::new(a.validation).map_err(super::with_driver_hint)?);
    let report = InstanceReport::new(&instance)?;
    let profile = a.device_profile.as_deref().filter(|s| !s.is_empty()).map(DeviceProfile::from_arg).transpose()?;
    let devices: Vec<Device> = enumerate(&instance, profile.as_ref())?
        .into_iter()
        .map(|(pd, info)| {
            // A logical device tells which library serves the device's calls; usable devices only.
            let in_use =
                info.unusable.is_none().then(|| VkDevice::new(instance.clone(), &DeviceSelector::Index(info.index)).ok());
            let in_use = in_use.flatten().and_then(|d| DriverInUse::of(&d, &report.drivers));
            Device { report: DeviceReport::new(&instance, pd, in_use), info }
        })
        .collect();
    let info = Info { instance: report, devices };
    if a.json {
        println!("{}", serde_json::to_string_pretty(&info).context("serialising device info")?);
        return Ok(());
    }
    let i = &info.instance;
    println!("Vulkan loader {}", i.loader_version);
    let layers: Vec<&str> = i.layers.iter().map(|l| l.name.as_str()).collect();
    println!(
        "instance layers: {} (validation layer {})",
        if layers.is_empty() { "none".into() } else { layers.join(", ") },
        if i.validation_layer { "installed" } else { "not installed: apt-get install vulkan-validationlayers" }
    );
    let d = &i.drivers;
    println!(
        "driver manifests ({}):",
        if d.source == "search path" { "the loader's search path".into() } else { format!("from {}", d.source) }
    );
    if d.manifests.is_empty() {
        println!("    none found in {}", d.searched.iter().map(|p| shown(p)).collect::<Vec<_>>().join(", "));
    }
    for m in &d.manifests {
        println!(
            "    {} → {} (API {})",
            shown(&m.path),
            printable(m.library_path.as_deref().unwrap_or("no library_path")),
            m.api_version.as_deref().unwrap_or("?")
        );
    }
    if info.devices.is_empty() {
        println!("no Vulkan devices (install mesa-vulkan-drivers for lavapipe)");
    }
    for dev in &info.devices {
        let d = &dev.info;
        println!("[{}] {} ({}), Vulkan {}, driver {}", d.index, d.name, d.device_type, d.api_version, d.driver);
        println!("    usable: {}", d.unusable.as_deref().map(|w| format!("no, {w}")).unwrap_or("yes".into()));
        if let Some(p) = &d.profile {
            println!(
                "    as device profile {p} narrows it (the limits and features below; memory and queues are the device's own)"
            );
        }
        match &dev.report.driver_in_use {
            Some(u) => println!(
                "    driver in use: {} ({}; the library holding its vkQueueSubmit)",
                shown(&u.library),
                u.manifest.as_ref().map_or(
                    "no manifest names it: a layer intercepts the call (without --validation the driver shows)".into(),
                    |m| format!("manifest {}", shown(m))
                )
            ),
            None => println!("    driver in use: unknown (no logical device on it, or no /proc/self/maps)"),
        }
        println!(
            "    dynamic rendering {}, synchronization2 {}, pipeline statistics {}, geometry shader (flat shading) {}",
            d.dynamic_rendering, d.synchronization2, d.pipeline_statistics_query, d.geometry_shader
        );
        println!(
            "    storage images: extended formats {}, read without format {}",
            d.storage_image_extended_formats, d.storage_image_read_without_format
        );
        println!(
            "    timestamps: period {} ns, {} valid bits (graphics+compute family); subgroup size {}",
            d.timestamp_period_ns, d.timestamp_valid_bits, d.subgroup_size
        );
        println!(
            "    max image 2D {}, compute workgroup invocations {}, shared memory {} B, storage buffer range {} B, push constants {} B",
            d.max_image_dimension_2d, d.max_compute_workgroup_invocations, d.max_compute_shared_memory, d.max_storage_buffer_range, d.max_push_constants_size
        );
        for h in &dev.report.memory_heaps {
            println!("    memory heap {}: {} {}", h.index, mib(h.size_bytes), h.flags.join(" | "));
        }
        for t in &dev.report.memory_types {
            println!(
                "    memory type {}: heap {}, {}",
                t.index,
                t.heap,
                if t.flags.is_empty() { "no properties".into() } else { t.flags.join(" | ") }
            );
        }
        for q in &dev.report.queue_families {
            let [gx, gy, gz] = q.min_image_transfer_granularity;
            println!(
                "    queue family {}: {} × {}, timestampValidBits {}, image transfer granularity {gx}×{gy}×{gz}",
                q.index,
                q.queue_count,
                q.flags.join(" | "),
                q.timestamp_valid_bits
            );
        }
    }
    Ok(())
}
