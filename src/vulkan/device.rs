//! Physical-device choice and the logical device: one queue family that does graphics and compute,
//! Vulkan 1.3 core features dynamic rendering and synchronization2, nothing for presentation.

use super::instance::Instance;
use crate::error::{Error, Result};
use ash::vk;
use std::sync::Arc;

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
impl std::fmt::Display for DeviceSelector {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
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
    pub subgroup_size: u32,
    /// Subgroup arithmetic and ballot in compute shaders (the in-pass tile-bounds reduction;
    /// subgroupBroadcastFirst in the tile culling and lighting passes).
    pub subgroup_arithmetic_and_ballot: bool,
    pub dynamic_rendering: bool,
    pub synchronization2: bool,
    pub pipeline_statistics_query: bool,
    /// Needed by flat shading: gl_PrimitiveID in a fragment shader declares the Geometry capability.
    pub geometry_shader: bool,
    pub storage_image_extended_formats: bool,
    pub storage_image_read_without_format: bool,
    /// Why illume cannot use this device, if it cannot.
    pub unusable: Option<String>,
}

pub struct Device {
    pub instance: Arc<Instance>,
    pub physical: vk::PhysicalDevice,
    pub raw: ash::Device,
    pub queue: vk::Queue,
    pub queue_family: u32,
    pub info: DeviceInfo,
    pub memory_properties: vk::PhysicalDeviceMemoryProperties,
    pub debug_utils: Option<ash::ext::debug_utils::Device>,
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

fn graphics_compute_family(instance: &Instance, pd: vk::PhysicalDevice) -> Option<u32> {
    // SAFETY: `pd` was enumerated from this instance.
    let families = unsafe { instance.raw.get_physical_device_queue_family_properties(pd) };
    let want = vk::QueueFlags::GRAPHICS | vk::QueueFlags::COMPUTE;
    families.iter().position(|f| f.queue_flags.contains(want)).map(|i| i as u32)
}

/// Describes every physical device (for `illume info` and for choosing one).
pub fn enumerate(instance: &Instance) -> Result<Vec<(vk::PhysicalDevice, DeviceInfo)>> {
    // SAFETY: plain queries on a live instance; the returned handles belong to it.
    let devices = unsafe { instance.raw.enumerate_physical_devices() }?;
    Ok(devices.into_iter().enumerate().map(|(index, pd)| (pd, describe(instance, pd, index))).collect())
}

fn describe(instance: &Instance, pd: vk::PhysicalDevice, index: usize) -> DeviceInfo {
    let mut driver = vk::PhysicalDeviceDriverProperties::default();
    let mut subgroup = vk::PhysicalDeviceSubgroupProperties::default();
    let mut props2 = vk::PhysicalDeviceProperties2::default().push_next(&mut driver).push_next(&mut subgroup);
    let mut f13 = vk::PhysicalDeviceVulkan13Features::default();
    let mut features2 = vk::PhysicalDeviceFeatures2::default().push_next(&mut f13);
    // SAFETY: `pd` belongs to this instance; the chained structs are locals that outlive the calls.
    unsafe {
        instance.raw.get_physical_device_properties2(pd, &mut props2);
        instance.raw.get_physical_device_features2(pd, &mut features2);
    }
    let p = props2.properties;
    let f = features2.features;
    let timestamp_valid_bits = graphics_compute_family(instance, pd)
        // SAFETY: as above.
        .map(|q| unsafe { instance.raw.get_physical_device_queue_family_properties(pd) }[q as usize].timestamp_valid_bits)
        .unwrap_or(0);
    let api = p.api_version;
    let unusable = if api < vk::API_VERSION_1_3 {
        Some("needs Vulkan 1.3".to_string())
    } else if f13.dynamic_rendering == 0 || f13.synchronization2 == 0 {
        Some("lacks dynamic rendering or synchronization2".to_string())
    } else if !(subgroup.supported_operations.contains(vk::SubgroupFeatureFlags::ARITHMETIC | vk::SubgroupFeatureFlags::BALLOT)
        && subgroup.supported_stages.contains(vk::ShaderStageFlags::COMPUTE))
    {
        Some("lacks subgroup arithmetic or ballot in compute shaders".to_string())
    } else if graphics_compute_family(instance, pd).is_none() {
        Some("has no graphics+compute queue family".to_string())
    } else {
        None
    };
    DeviceInfo {
        index,
        name: p.device_name_as_c_str().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default(),
        device_type: format!("{:?}", p.device_type),
        driver: format!(
            "{} {}",
            driver.driver_name_as_c_str().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default(),
            driver.driver_info_as_c_str().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default()
        ),
        api_version: format!("{}.{}.{}", vk::api_version_major(api), vk::api_version_minor(api), vk::api_version_patch(api)),
        timestamp_period_ns: p.limits.timestamp_period,
        timestamp_valid_bits,
        max_compute_workgroup_invocations: p.limits.max_compute_work_group_invocations,
        max_compute_workgroup_size_x: p.limits.max_compute_work_group_size[0],
        max_compute_shared_memory: p.limits.max_compute_shared_memory_size,
        max_image_dimension_2d: p.limits.max_image_dimension2_d,
        max_storage_buffer_range: p.limits.max_storage_buffer_range,
        max_push_constants_size: p.limits.max_push_constants_size,
        subgroup_size: subgroup.subgroup_size,
        subgroup_arithmetic_and_ballot: subgroup
            .supported_operations
            .contains(vk::SubgroupFeatureFlags::ARITHMETIC | vk::SubgroupFeatureFlags::BALLOT)
            && subgroup.supported_stages.contains(vk::ShaderStageFlags::COMPUTE),
        dynamic_rendering: f13.dynamic_rendering != 0,
        synchronization2: f13.synchronization2 != 0,
        pipeline_statistics_query: f.pipeline_statistics_query != 0,
        geometry_shader: f.geometry_shader != 0,
        storage_image_extended_formats: f.shader_storage_image_extended_formats != 0,
        storage_image_read_without_format: f.shader_storage_image_read_without_format != 0,
        unusable,
    }
}

impl Device {
    pub fn new(instance: Arc<Instance>, selector: &DeviceSelector) -> Result<Arc<Self>> {
        let all = enumerate(&instance)?;
        if all.is_empty() {
            return Err(Error::Vulkan("no Vulkan device found; install mesa-vulkan-drivers for lavapipe (CPU Vulkan)".into()));
        }
        let usable = || all.iter().filter(|(_, i)| i.unusable.is_none());
        let chosen = match selector {
            DeviceSelector::Auto => usable().min_by_key(|(_, i)| (type_rank(device_type(i)), i.index)),
            DeviceSelector::Index(n) => all.get(*n),
            DeviceSelector::Name(s) => all.iter().find(|(_, i)| i.name.to_lowercase().contains(&s.to_lowercase())),
        };
        let Some((pd, info)) = chosen.cloned() else {
            let names: Vec<String> = all.iter().map(|(_, i)| format!("{}: {}", i.index, i.name)).collect();
            return Err(Error::Vulkan(format!("no usable device matches {selector} (devices: {})", names.join(", "))));
        };
        if let Some(why) = &info.unusable {
            return Err(Error::Vulkan(format!("device {} '{}' {why}", info.index, info.name)));
        }
        let queue_family = graphics_compute_family(&instance, pd).expect("checked by describe()");

        // One queue does everything: headless rendering has no present queue, and one queue means
        // no ownership transfers between families.
        let priorities = [1.0];
        let queue_info = [vk::DeviceQueueCreateInfo::default().queue_family_index(queue_family).queue_priorities(&priorities)];
        // maintenance4 (required by Vulkan 1.3) lets SPIR-V 1.6 shaders use LocalSizeId, which glslang emits.
        let mut f13 =
            vk::PhysicalDeviceVulkan13Features::default().dynamic_rendering(true).synchronization2(true).maintenance4(true);
        let features = vk::PhysicalDeviceFeatures::default()
            .pipeline_statistics_query(info.pipeline_statistics_query)
            .geometry_shader(info.geometry_shader)
            .shader_storage_image_extended_formats(info.storage_image_extended_formats);
        let create =
            vk::DeviceCreateInfo::default().queue_create_infos(&queue_info).enabled_features(&features).push_next(&mut f13);
        // SAFETY: `pd` belongs to `instance`; the create-info chain points at locals alive for the call.
        let raw = unsafe { instance.raw.create_device(pd, &create, None) }?;
        // SAFETY: family and index 0 were requested above.
        let queue = unsafe { raw.get_device_queue(queue_family, 0) };
        // SAFETY: plain query.
        let memory_properties = unsafe { instance.raw.get_physical_device_memory_properties(pd) };
        let debug_utils = instance.debug_utils.as_ref().map(|_| ash::ext::debug_utils::Device::new(&instance.raw, &raw));
        let device = Device { instance, physical: pd, raw, queue, queue_family, info, memory_properties, debug_utils };
        device.name(device.queue, "illume queue (graphics+compute)");
        Ok(Arc::new(device))
    }

    /// Names an object with debug utils (no-op where the extension is absent).
    pub fn name<H: vk::Handle>(&self, handle: H, name: &str) {
        super::debug::set_name(self.debug_utils.as_ref(), handle, name);
    }

    pub fn is_lavapipe(&self) -> bool {
        self.info.name.contains("llvmpipe") || self.info.driver.to_lowercase().contains("llvmpipe")
    }
}

fn device_type(info: &DeviceInfo) -> vk::PhysicalDeviceType {
    match info.device_type.as_str() {
        "DISCRETE_GPU" => vk::PhysicalDeviceType::DISCRETE_GPU,
        "INTEGRATED_GPU" => vk::PhysicalDeviceType::INTEGRATED_GPU,
        "VIRTUAL_GPU" => vk::PhysicalDeviceType::VIRTUAL_GPU,
        "CPU" => vk::PhysicalDeviceType::CPU,
        _ => vk::PhysicalDeviceType::OTHER,
    }
}

impl Drop for Device {
    fn drop(&mut self) {
        // SAFETY: every child object holds an Arc<Device>, so all are destroyed by now; waiting idle
        // first makes sure no submitted work still uses the device.
        unsafe {
            let _ = self.raw.device_wait_idle();
            self.raw.destroy_device(None);
        }
    }
}
