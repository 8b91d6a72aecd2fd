//! The long-lived part: instance, device, the pipelines made so far (and the VkPipelineCache they
//! are made through), the choices the device's capabilities made, and one frame's worth of reusable
//! resources.

use super::frame_resources::FrameResources;
use crate::error::Result;
use crate::passes::needs::{self, DeviceChoices, Fallback};
use crate::vulkan::commands::DEFAULT_FENCE_TIMEOUT;
use crate::vulkan::{
    CacheLocation, CapabilityFilter, Device, DeviceProfile, DeviceRequest, DeviceSelector, FaultPlan, Instance, PipelineCache,
    Pipelines, ValidationLog,
};
use ash::vk;
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::Duration;

#[derive(Clone, Debug)]
pub struct ContextOptions {
    /// Enable the Khronos validation layer, with synchronization validation; warnings and errors
    /// are collected (see [`Context::take_validation_messages`]). Also enabled by the env var
    /// ILLUME_VALIDATION=1.
    pub validation: bool,
    pub device: DeviceSelector,
    /// Where the pipeline cache lives on disk (default: the XDG cache directory).
    pub pipeline_cache: CacheLocation,
    /// How long one submission may run before the device counts as hung and the context stops
    /// (default [`DEFAULT_FENCE_TIMEOUT`]).
    pub fence_timeout: Duration,
    /// The device to run as: its capabilities narrowed to the Vulkan 1.3 minimum
    /// ([`DeviceProfile::minimum`]) or to a Khronos Vulkan Profiles description, before anything is
    /// made, so that every choice and check follows the profile's limits. None: the device's own.
    pub device_profile: Option<DeviceProfile>,
    /// Capabilities to take away from the device before it is made: the engine then runs as on a
    /// lesser device (its fallbacks and "X needs Y" errors). For tests.
    pub restrict: Option<CapabilityFilter>,
    /// Vulkan calls to fail from the start, Context::new's own included (tests of error paths).
    pub faults: Option<FaultPlan>,
    /// Where validation messages go (default: a log of the context's own); one the caller keeps
    /// can be read even when Context::new fails, and after the context is dropped.
    pub validation_log: Option<ValidationLog>,
}

impl Default for ContextOptions {
    fn default() -> Self {
        ContextOptions {
            validation: false,
            device: DeviceSelector::default(),
            pipeline_cache: CacheLocation::default(),
            fence_timeout: DEFAULT_FENCE_TIMEOUT,
            device_profile: None,
            restrict: None,
            faults: None,
            validation_log: None,
        }
    }
}

/// One device and what lives as long as it.
///
/// `Context` is `Send + Sync`, and frames from several threads take turns. What needs external
/// synchronisation is reachable only through a lock: the queue through its mutex in [`Device`];
/// the command pool and its command buffer ([`Commands`](crate::vulkan::Commands), `&mut` to
/// use), the descriptor pool (`!Sync`), the queries and the per-frame buffers through the frame
/// mutex; the pipeline map through its own mutex (a VkPipelineCache is internally synchronised).
/// Buffers, images and pipelines are plain handles read by many, written by none after creation.
pub struct Context {
    // Field order is drop order: the frame's resources and the pipelines go before the device.
    frame: Mutex<FrameResources>,
    pub pipelines: Pipelines,
    /// What the device's capabilities made the context choose, and the fallbacks taken.
    pub choices: DeviceChoices,
    pub device: Arc<Device>,
}

/// The compiler checks the claim above.
const _: fn() = || {
    fn send_sync<T: Send + Sync>() {}
    send_sync::<Context>();
    send_sync::<crate::resources::GpuScene>();
    send_sync::<crate::resources::FrameTargets>();
};

impl Context {
    pub fn new(options: &ContextOptions) -> Result<Self> {
        let validation = options.validation || std::env::var("ILLUME_VALIDATION").is_ok_and(|v| v == "1");
        let instance = Arc::new(Instance::with_log(validation, options.validation_log.clone().unwrap_or_default())?);
        // Exactly the features the passes may use, where the device has them (passes/needs.rs).
        let request = DeviceRequest {
            features: needs::FEATURES.to_vec(),
            profile: options.device_profile.clone(),
            filter: options.restrict.clone(),
        };
        let device = Device::with_request(instance, &options.device, &request)?;
        device.faults.set(options.faults);
        let mut choices = DeviceChoices::new(&device.capabilities)?;
        for fallback in crate::passes::frame_fallbacks(&device.capabilities) {
            log::info!("{}: {fallback}", device.capabilities.name);
            choices.fallbacks.push(fallback);
        }
        let cache = PipelineCache::open(&device, &options.pipeline_cache)?;
        log::debug!("{cache}");
        let frame = FrameResources::new(&device, options.fence_timeout)?;
        Ok(Context { frame: Mutex::new(frame), pipelines: Pipelines::new(cache), choices, device })
    }

    /// Validation warnings and errors since the last call (always empty without validation).
    pub fn take_validation_messages(&self) -> Vec<String> {
        self.device.instance.validation.take()
    }

    /// The validation log itself, which outlives the context: what the layer reports when the
    /// device is destroyed (objects never destroyed) is read from it after the context is gone.
    pub fn validation_log(&self) -> ValidationLog {
        self.device.instance.validation.clone()
    }

    /// The fallbacks this device made the context take (D24 depth, f16 normals, …).
    pub fn fallbacks(&self) -> &[Fallback] {
        &self.choices.fallbacks
    }

    /// Makes the next Vulkan calls of a kind fail (tests of the error paths); None clears it.
    pub fn inject_faults(&self, plan: Option<FaultPlan>) {
        self.device.faults.set(plan);
    }

    /// Injected failures still to come.
    pub fn faults_pending(&self) -> u32 {
        self.device.faults.pending()
    }

    /// How many VkDescriptorPools the frame's descriptor sets come from now: 1 while frames take
    /// no more than frames before them; a frame that outgrows them adds one, and the next frame
    /// starts from one again, sized for the most a frame took.
    pub fn descriptor_pools(&self) -> usize {
        self.frame().descriptors.pool_count()
    }

    /// The frame resources, for one frame at a time.
    pub(crate) fn frame(&self) -> MutexGuard<'_, FrameResources> {
        self.frame.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Records commands with `record`, submits them and waits (uploads).
    pub(crate) fn submit<R>(&self, name: &str, record: impl FnOnce(vk::CommandBuffer) -> R) -> Result<R> {
        self.frame().commands.run(name, record)
    }
}
