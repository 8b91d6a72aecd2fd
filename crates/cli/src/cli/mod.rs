//! Subcommands. Shared argument groups live here.

pub mod batch;
mod batch_trace;
pub mod bench;
pub mod chart;
mod force_arg;
pub mod info;
pub mod inspect;
mod lighting_args;
mod named;
pub mod profile;
pub mod render;
mod scene_args;
pub mod stability;

pub use force_arg::ForceArg;
pub use lighting_args::LightingArgs;
pub use named::{named, ShadingArg};
pub use scene_args::{RenderArgs, SceneArgs};

use illume::vulkan::{DeviceProfile, DeviceSelector};
use illume::ContextOptions;
use std::path::PathBuf;

#[derive(clap::Args, Clone, Debug)]
pub struct DeviceArgs {
    /// Vulkan device: index or name substring (default: a hardware GPU if present, else lavapipe)
    #[arg(long)]
    pub device: Option<String>,
    /// Enable the Khronos validation layer (also ILLUME_VALIDATION=1)
    #[arg(long)]
    pub validation: bool,
    /// Run as another device: `minimum` (every limit at the Vulkan 1.3 required value, no optional
    /// feature illume can do without) or a Khronos Vulkan Profiles JSON file (docs/device-profiles.md)
    #[arg(long, value_name = "minimum|FILE.json", env = "ILLUME_DEVICE_PROFILE")]
    pub device_profile: Option<String>,
}

impl DeviceArgs {
    pub fn context(&self) -> anyhow::Result<illume::Context> {
        self.context_as(self.profile()?)
    }

    /// The device profile asked for, read now: a command reads it before its scene, so that a bad
    /// profile costs nothing.
    pub fn profile(&self) -> anyhow::Result<Option<DeviceProfile>> {
        Ok(self.device_profile.as_deref().filter(|s| !s.is_empty()).map(DeviceProfile::from_arg).transpose()?)
    }

    /// The context on the device asked for, run as `device_profile`.
    pub fn context_as(&self, device_profile: Option<DeviceProfile>) -> anyhow::Result<illume::Context> {
        illume::Context::new(&ContextOptions {
            validation: self.validation,
            device: self.device.as_deref().map(DeviceSelector::parse).unwrap_or_default(),
            device_profile,
            ..Default::default()
        })
        .map_err(with_driver_hint)
    }
}

/// An error when the validation layer (on with `--validation` or ILLUME_VALIDATION=1) reported
/// anything: a run that drew a validation message is a failed run, so scripts and tests see it.
pub fn check_validation(ctx: &illume::Context) -> anyhow::Result<()> {
    let messages = ctx.take_validation_messages();
    match messages.first() {
        Some(first) => anyhow::bail!("{} validation messages, first: {}", messages.len(), first.replace('\n', " ")),
        None => Ok(()),
    }
}

/// A Vulkan start-up error, with what to install when the loader found no driver at all (it
/// answers VK_ERROR_INCOMPATIBLE_DRIVER then).
pub fn with_driver_hint(e: illume::Error) -> anyhow::Error {
    let text = e.to_string();
    if text.contains("ERROR_INCOMPATIBLE_DRIVER") {
        anyhow::anyhow!("{text}: no Vulkan driver found; install mesa-vulkan-drivers (lavapipe, CPU Vulkan) or your GPU's driver")
    } else {
        e.into()
    }
}

/// The default scene shipped in the repository's assets/.
pub fn default_scene() -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/default.gltf"))
}
