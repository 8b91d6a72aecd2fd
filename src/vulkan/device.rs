//! Physical-device choice and the logical device: one queue family that does graphics and compute,
//! the features its users ask for where the device has them, nothing for presentation.
//!
//! What the device can do is its [`Capabilities`] (capabilities.rs), queried once; after creation
//! they list the features actually enabled, so everything that checks a feature checks what it may
//! use. The device also remembers being lost: after VK_ERROR_DEVICE_LOST (or a fence wait that
//! timed out) every further submission is refused with the same error.

use super::capabilities::{Capabilities, CapabilityFilter, Feature, Need};
use super::faults::{Call, Faults};
use super::instance::Instance;
use super::profile::DeviceProfile;
use crate::error::{Error, Result};
use ash::prelude::VkResult;
use ash::vk;
use std::fmt;
use std::sync::atomic::{AtomicU32, AtomicU64};
use std::sync::{Arc, Mutex};
use std::time::Duration;

/// Which physical device to use: `--device INDEX|NAME-SUBSTRING`, or the default preference.
#[derive(Clone, Debug, Default)]
pub enum DeviceSelector {
    /// A hardware GPU if present (discrete, then integrated, then virtual), else a CPU device (lavapipe).
    #[default]
    Auto,
    Index(usize),
    Name(String),
}

/// As the user wrote it (`--device` takes an index or a name substring).
impl fmt::Display for DeviceSelector {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            DeviceSelector::Auto => f.write_str("the default choice"),
            DeviceSelector::Index(i) => write!(f, "index {i}"),
            DeviceSelector::Name(s) => write!(f, "'{s}'"),
        }
    }
}

impl DeviceSelector {
    pub fn parse(s: &str) -> Self {
        s.parse().map(DeviceSelector::Index).unwrap_or_else(|_| DeviceSelector::Name(s.to_string()))
    }
}

/// The features the Vulkan layer itself records with, which every device must have: pipelines are
/// made for dynamic rendering (pipeline.rs), barriers and timestamps are synchronization2's
/// (access.rs, query.rs), and compute shaders take their workgroup size from specialisation
/// constants (LocalSizeId).
pub const LAYER_FEATURES: [Feature; 3] = [Feature::DynamicRendering, Feature::Synchronization2, Feature::Maintenance4];

/// What the device's user asks for.
#[derive(Clone, Debug, Default)]
pub struct DeviceRequest {
    /// Features to enable where the device has them, besides [`LAYER_FEATURES`].
    pub features: Vec<Feature>,
    /// The device to run as (the spec's minimum, or a Khronos Vulkan Profiles file): the real
    /// capabilities are narrowed to it first.
    pub profile: Option<DeviceProfile>,
    /// Capabilities to take away next (tests of fallbacks and errors).
    pub filter: Option<CapabilityFilter>,
}

/// What `illume info` prints and what the engine relies on.
#[derive(Clone, Debug, serde::Serialize)]
pub struct DeviceInfo {
    pub index: usize,
    pub name: String,
    pub device_type: String,
    pub driver: String,
    pub api_version: String,
    pub timestamp_period_ns: f32,
    pub timestamp_valid_bits: u32,
    pub max_compute_workgroup_invocations: u32,
    pub max_compute_workgroup_size_x: u32,
    pub max_compute_shared_memory: u32,
    pub max_image_dimension_2d: u32,
    pub max_storage_buffer_range: u32,
    pub max_push_constants_size: u32,
    pub max_memory_allocation_size: u64,
    pub subgroup_size: u32,
    /// Subgroup arithmetic and ballot in compute shaders (in-pass culling's tile-bounds reduction;
    /// subgroupBroadcastFirst in the tile culling and lighting passes, which have variants without).
    pub subgroup_arithmetic_and_ballot: bool,
    pub dynamic_rendering: bool,
    pub synchronization2: bool,
    pub pipeline_statistics_query: bool,
    /// Needed by flat shading: gl_PrimitiveID in a fragment shader declares the Geometry capability.
    pub geometry_shader: bool,
    pub storage_image_extended_formats: bool,
    pub storage_image_read_without_format: bool,
    /// The device profile the values above are narrowed to, if any.
    pub profile: Option<String>,
    /// Why illume cannot use this device, if it cannot.
    pub unusable: Option<String>,
}

impl DeviceInfo {
    fn of(caps: &Capabilities, index: usize, read_without_format: bool) -> Self {
        let api = caps.api_version;
        let l = &caps.limits;
        DeviceInfo {
            index,
            name: caps.name.clone(),
            device_type: format!("{:?}", caps.device_type),
            driver: caps.driver.clone(),
            api_version: format!("{}.{}.{}", vk::api_version_major(api), vk::api_version_minor(api), vk::api_version_patch(api)),
            timestamp_period_ns: l.timestamp_period,
            timestamp_valid_bits: caps.queue.map_or(0, |q| q.timestamp_valid_bits),
            max_compute_workgroup_invocations: l.max_compute_work_group_invocations,
            max_compute_workgroup_size_x: l.max_compute_work_group_size[0],
            max_compute_shared_memory: l.max_compute_shared_memory_size,
            max_image_dimension_2d: l.max_image_dimension2_d,
            max_storage_buffer_range: l.max_storage_buffer_range,
            max_push_constants_size: l.max_push_constants_size,
            max_memory_allocation_size: caps.max_memory_allocation_size,
            subgroup_size: caps.subgroups.size,
            subgroup_arithmetic_and_ballot: caps.has(&Need::Subgroup(
                vk::ShaderStageFlags::COMPUTE,
                vk::SubgroupFeatureFlags::ARITHMETIC | vk::SubgroupFeatureFlags::BALLOT,
            )),
            dynamic_rendering: caps.has_feature(Feature::DynamicRendering),
            synchronization2: caps.has_feature(Feature::Synchronization2),
            pipeline_statistics_query: caps.has_feature(Feature::PipelineStatisticsQuery),
            geometry_shader: caps.has_feature(Feature::GeometryShader),
            storage_image_extended_formats: caps.has_feature(Feature::ShaderStorageImageExtendedFormats),
            storage_image_read_without_format: read_without_format,
            profile: caps.profile.clone(),
            unusable: unusable(caps),
        }
    }
}

/// Why a device with these capabilities cannot run illume at all, if it cannot.
fn unusable(caps: &Capabilities) -> Option<String> {
    if caps.api_version < vk::API_VERSION_1_3 {
        return Some("needs Vulkan 1.3".into());
    }
    if caps.queue.is_none() {
        return Some("has no graphics+compute queue family".into());
    }
    LAYER_FEATURES.iter().find(|&&f| !caps.has_feature(f)).map(|f| format!("lacks the {} feature", f.name()))
}

/// Why the device can no longer be used.
#[derive(Clone, Debug)]
enum Loss {
    /// VK_ERROR_DEVICE_LOST from this call.
    Lost(&'static str),
    /// A fence wait timed out on this submission.
    Hung(String, Duration),
}

pub struct Device {
    pub instance: Arc<Instance>,
    pub physical: vk::PhysicalDevice,
    pub raw: ash::Device,
    /// vkQueueSubmit and vkQueueWaitIdle need the queue externally synchronised: it is reachable
    /// only through this mutex ([`Device::submit`]).
    queue: Mutex<vk::Queue>,
    pub queue_family: u32,
    pub info: DeviceInfo,
    /// What the device can do, as created: the features are the ones enabled.
    pub capabilities: Capabilities,
    pub debug_utils: Option<ash::ext::debug_utils::Device>,
    loss: Mutex<Option<Loss>>,
    /// Injected failures (tests of the error paths).
    pub faults: Faults,
    /// Flushes and invalidations of mapped memory made so far (non-coherent memory only).
    pub host_cache_operations: HostCacheOperations,
    /// Memory allocations and samplers alive now, which maxMemoryAllocationCount and
    /// maxSamplerAllocationCount bound (src/vulkan/memory.rs and sampler.rs count them).
    pub live: LiveObjects,
}

/// Objects whose number alive at once the device limits.
#[derive(Debug, Default)]
pub struct LiveObjects {
    /// VkDeviceMemory allocations.
    pub allocations: AtomicU32,
    /// VkSampler objects.
    pub samplers: AtomicU32,
}

/// How often the host flushed its writes to, or invalidated its cache of, mapped memory that is not
/// HOST_COHERENT.
#[derive(Debug, Default)]
pub struct HostCacheOperations {
    pub flushes: AtomicU64,
    pub invalidations: AtomicU64,
}

fn type_rank(t: vk::PhysicalDeviceType) -> u32 {
    match t {
        vk::PhysicalDeviceType::DISCRETE_GPU => 0,
        vk::PhysicalDeviceType::INTEGRATED_GPU => 1,
        vk::PhysicalDeviceType::VIRTUAL_GPU => 2,
        vk::PhysicalDeviceType::CPU => 3,
        _ => 4,
    }
}

/// Every physical device with its capabilities.
fn physical_devices(instance: &Instance) -> Result<Vec<(vk::PhysicalDevice, Capabilities)>> {
    // SAFETY: plain query on a live instance; the returned handles belong to it.
    let devices = super::vk_call("vkEnumeratePhysicalDevices", unsafe { instance.raw.enumerate_physical_devices() })?;
    Ok(devices.into_iter().map(|pd| (pd, Capabilities::query(instance, pd))).collect())
}

fn read_without_format(instance: &Instance, pd: vk::PhysicalDevice) -> bool {
    // SAFETY: `pd` belongs to this instance.
    unsafe { instance.raw.get_physical_device_features(pd) }.shader_storage_image_read_without_format != 0
}

/// Describes every physical device (for `illume info` and for choosing one), as `profile` narrows
/// it where one is given.
pub fn enumerate(instance: &Instance, profile: Option<&DeviceProfile>) -> Result<Vec<(vk::PhysicalDevice, DeviceInfo)>> {
    physical_devices(instance)?
        .into_iter()
        .enumerate()
        .map(|(index, (pd, caps))| {
            let caps = match profile {
                Some(p) => p.apply(&caps)?,
                None => caps,
            };
            Ok((pd, DeviceInfo::of(&caps, index, read_without_format(instance, pd))))
        })
        .collect()
}

impl Device {
    /// The device `selector` picks, with every feature of [`Feature::ALL`] it has enabled.
    pub fn new(instance: Arc<Instance>, selector: &DeviceSelector) -> Result<Arc<Self>> {
        Device::with_request(instance, selector, &DeviceRequest { features: Feature::ALL.to_vec(), ..Default::default() })
    }

    /// The device `selector` picks, with [`LAYER_FEATURES`] and those of `request.features` it has
    /// enabled, and nothing else.
    pub fn with_request(instance: Arc<Instance>, selector: &DeviceSelector, request: &DeviceRequest) -> Result<Arc<Self>> {
        let all = physical_devices(&instance)?;
        if all.is_empty() {
            return Err(Error::Unsupported(
                "no Vulkan device found; install mesa-vulkan-drivers for lavapipe (CPU Vulkan)".into(),
            ));
        }
        let chosen = match selector {
            DeviceSelector::Auto => all
                .iter()
                .enumerate()
                .filter(|(_, (_, c))| unusable(c).is_none())
                .min_by_key(|(i, (_, c))| (type_rank(c.device_type), *i)),
            DeviceSelector::Index(n) => all.get(*n).map(|d| (*n, d)),
            DeviceSelector::Name(s) => {
                all.iter().enumerate().find(|(_, (_, c))| c.name.to_lowercase().contains(&s.to_lowercase()))
            }
        };
        let Some((index, (pd, real))) = chosen else {
            let names: Vec<String> = all.iter().enumerate().map(|(i, (_, c))| format!("{i}: {}", c.name)).collect();
            return Err(Error::Unsupported(format!("no usable device matches {selector} (devices: {})", names.join(", "))));
        };
        let pd = *pd;
        let profiled = match &request.profile {
            Some(profile) => profile.apply(real)?,
            None => real.clone(),
        };
        let mut caps = match &request.filter {
            Some(filter) => filter.apply(&profiled),
            None => profiled,
        };
        if let Some(why) = unusable(&caps) {
            return Err(Error::Unsupported(format!("device {index} '{}' {why}", caps.name)));
        }
        let queue_family = caps.queue.expect("checked by unusable()").index;
        let enabled: Vec<Feature> = Feature::ALL
            .into_iter()
            .filter(|f| caps.has_feature(*f) && (LAYER_FEATURES.contains(f) || request.features.contains(f)))
            .collect();
        caps.features = enabled.clone();
        let info = DeviceInfo::of(&caps, index, read_without_format(&instance, pd));

        // One queue does everything: headless rendering has no present queue, and one queue means
        // no ownership transfers between families.
        let priorities = [1.0];
        let queue_info = [vk::DeviceQueueCreateInfo::default().queue_family_index(queue_family).queue_priorities(&priorities)];
        let on = |f| enabled.contains(&f);
        let mut f13 = vk::PhysicalDeviceVulkan13Features::default()
            .dynamic_rendering(on(Feature::DynamicRendering))
            .synchronization2(on(Feature::Synchronization2))
            .maintenance4(on(Feature::Maintenance4));
        let features = vk::PhysicalDeviceFeatures::default()
            .pipeline_statistics_query(on(Feature::PipelineStatisticsQuery))
            .geometry_shader(on(Feature::GeometryShader))
            .shader_storage_image_extended_formats(on(Feature::ShaderStorageImageExtendedFormats))
            .full_draw_index_uint32(on(Feature::FullDrawIndexUint32))
            .shader_sampled_image_array_dynamic_indexing(on(Feature::SampledImageArrayDynamicIndexing));
        let create =
            vk::DeviceCreateInfo::default().queue_create_infos(&queue_info).enabled_features(&features).push_next(&mut f13);
        log::debug!("creating {} with {:?}", caps.name, enabled);
        // SAFETY: `pd` belongs to `instance`; the create-info chain points at locals alive for the call.
        let raw = super::vk_call("vkCreateDevice", unsafe { instance.raw.create_device(pd, &create, None) })?;
        // SAFETY: family and index 0 were requested above.
        let queue = unsafe { raw.get_device_queue(queue_family, 0) };
        let debug_utils = instance.debug_utils.as_ref().map(|_| ash::ext::debug_utils::Device::new(&instance.raw, &raw));
        let device = Device {
            instance,
            physical: pd,
            raw,
            queue: Mutex::new(queue),
            queue_family,
            info,
            capabilities: caps,
            debug_utils,
            loss: Mutex::new(None),
            faults: Faults::default(),
            host_cache_operations: HostCacheOperations::default(),
            live: LiveObjects::default(),
        };
        device.name(queue, "illume queue (graphics+compute)");
        Ok(Arc::new(device))
    }

    /// Names an object with debug utils (no-op where the extension is absent).
    pub fn name<H: vk::Handle>(&self, handle: H, name: &str) {
        super::debug::set_name(self.debug_utils.as_ref(), handle, name);
    }

    pub fn is_lavapipe(&self) -> bool {
        self.info.name.contains("llvmpipe") || self.info.driver.to_lowercase().contains("llvmpipe")
    }

    /// The result of the Vulkan call `call` as an [`Error`]; VK_ERROR_DEVICE_LOST is remembered.
    pub fn vk<T>(&self, call: &'static str, result: VkResult<T>) -> Result<T> {
        result.map_err(|r| self.error(call, r))
    }

    /// The failure `result` of `call` as an [`Error`]; VK_ERROR_DEVICE_LOST is remembered.
    pub fn error(&self, call: &'static str, result: vk::Result) -> Error {
        if result == vk::Result::ERROR_DEVICE_LOST {
            self.set_loss(Loss::Lost(call));
        }
        Error::vk(call, result)
    }

    /// Makes an object with `create` (the call `call`), unless an injected fault fails it first.
    pub(crate) fn create<T>(&self, call: &'static str, create: impl FnOnce() -> VkResult<T>) -> Result<T> {
        self.faults.check(call, if call == "vkAllocateMemory" { Call::Allocate } else { Call::Create })?;
        self.vk(call, create())
    }

    /// Submits to the queue, holding its lock. Refused once the device is lost.
    pub(crate) fn submit(&self, submits: &[vk::SubmitInfo], fence: vk::Fence) -> Result<()> {
        self.alive()?;
        self.faults.check("vkQueueSubmit", Call::Submit).inspect_err(|_| self.set_loss(Loss::Lost("vkQueueSubmit")))?;
        let queue = self.queue.lock().unwrap_or_else(|e| e.into_inner());
        // SAFETY: the queue is externally synchronised by its mutex; the caller's submits point at
        // command buffers in the executable state and an unsignalled fence.
        self.vk("vkQueueSubmit", unsafe { self.raw.queue_submit(*queue, submits, fence) })
    }

    /// Err once the device was lost or hung: nothing more may be submitted to it.
    pub fn alive(&self) -> Result<()> {
        match &*self.loss.lock().unwrap_or_else(|e| e.into_inner()) {
            None => Ok(()),
            Some(Loss::Lost(call)) => Err(Error::DeviceLost { call }),
            Some(Loss::Hung(what, timeout)) => Err(Error::Timeout { what: what.clone(), timeout: *timeout }),
        }
    }

    /// Whether a fence wait timed out: the device may still be running that submission, so nothing
    /// it may use can be destroyed. Every wrapper's Drop then leaves its object to the process's
    /// exit (a leak, not a use after free), and the device and instance stay too.
    pub fn hung(&self) -> bool {
        matches!(*self.loss.lock().unwrap_or_else(|e| e.into_inner()), Some(Loss::Hung(..)))
    }

    /// Marks the device hung: a fence wait on `what` timed out.
    pub(crate) fn set_hung(&self, what: &str, timeout: Duration) {
        self.set_loss(Loss::Hung(what.to_string(), timeout));
    }

    fn set_loss(&self, loss: Loss) {
        let mut current = self.loss.lock().unwrap_or_else(|e| e.into_inner());
        if current.is_none() {
            log::error!("{}: the device is no longer usable ({loss:?})", self.info.name);
            *current = Some(loss);
        }
    }
}

impl Drop for Device {
    fn drop(&mut self) {
        if self.hung() {
            // Its children were left alive (see `hung`); destroying the device or the instance
            // under them would be invalid, and waiting idle might never return.
            log::error!("{}: hung; the device and its objects are left to the process's exit", self.info.name);
            std::mem::forget(self.instance.clone());
            return;
        }
        // SAFETY: every child object holds an Arc<Device>, so all are destroyed by now; waiting idle
        // first makes sure no submitted work still uses the device (the queue mutex is ours alone).
        unsafe {
            let _ = self.raw.device_wait_idle();
            self.raw.destroy_device(None);
        }
    }
}
