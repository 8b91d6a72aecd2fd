//! What a physical device can do, queried once, in one place: its Vulkan 1.0–1.3 features (those
//! illume may enable), limits, subgroup support, the graphics+compute queue family, the format
//! features of every format illume uses, and its memory heaps and types.
//!
//! Everything that depends on the device reads a [`Capabilities`], never the driver directly: the
//! passes state what they need as [`Need`]s (src/passes/needs.rs) and ask [`Capabilities::require`],
//! which answers "X needs Y; <device> lacks it"; fallbacks are chosen from it in the same place. A
//! [`CapabilityFilter`] can take capabilities away before the device is created, so that tests run
//! the engine as it runs on a lesser device.

use super::instance::Instance;
use ash::vk;
use std::fmt;
use std::sync::Arc;

/// A device feature illume may enable. The device is created with exactly the ones its passes may
/// use and the device has (src/passes/needs.rs lists who needs which).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize)]
pub enum Feature {
    /// 1.0 `geometryShader`: gl_PrimitiveID in a fragment shader (SPIR-V `Geometry`), flat shading.
    GeometryShader,
    /// 1.0 `pipelineStatisticsQuery`: shader invocations per pass.
    PipelineStatisticsQuery,
    /// 1.0 `shaderStorageImageExtendedFormats`: RG16_SNORM storage images (octahedral normals).
    ShaderStorageImageExtendedFormats,
    /// 1.0 `fullDrawIndexUint32`: index values past maxDrawIndexedIndexValue (2^24 − 1 without it).
    FullDrawIndexUint32,
    /// 1.3 `dynamicRendering`: rendering without VkRenderPass and VkFramebuffer objects.
    DynamicRendering,
    /// 1.3 `synchronization2`: vkCmdPipelineBarrier2 and vkCmdWriteTimestamp2.
    Synchronization2,
    /// 1.3 `maintenance4`: workgroup sizes from specialisation constants (SPIR-V `LocalSizeId`,
    /// which glslang writes for `local_size_x_id`).
    Maintenance4,
    /// 1.0 `shaderSampledImageArrayDynamicIndexing`: a texture array indexed by a value uniform in
    /// a draw (the material's texture index).
    SampledImageArrayDynamicIndexing,
}

impl Feature {
    pub const ALL: [Feature; 8] = [
        Feature::GeometryShader,
        Feature::PipelineStatisticsQuery,
        Feature::ShaderStorageImageExtendedFormats,
        Feature::FullDrawIndexUint32,
        Feature::DynamicRendering,
        Feature::Synchronization2,
        Feature::Maintenance4,
        Feature::SampledImageArrayDynamicIndexing,
    ];

    /// Its name in the Vulkan spec.
    pub fn name(self) -> &'static str {
        match self {
            Feature::GeometryShader => "geometryShader",
            Feature::PipelineStatisticsQuery => "pipelineStatisticsQuery",
            Feature::ShaderStorageImageExtendedFormats => "shaderStorageImageExtendedFormats",
            Feature::FullDrawIndexUint32 => "fullDrawIndexUint32",
            Feature::DynamicRendering => "dynamicRendering",
            Feature::Synchronization2 => "synchronization2",
            Feature::Maintenance4 => "maintenance4",
            Feature::SampledImageArrayDynamicIndexing => "shaderSampledImageArrayDynamicIndexing",
        }
    }
}

/// How an image of some format is used; each is a format feature the device must report for
/// optimally tiled images.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FormatUse {
    StorageImage,
    ColorAttachment,
    /// A colour attachment that fixed-function blending writes (COLOR_ATTACHMENT_BLEND: mandatory
    /// for RGBA16F, not for RGBA32F).
    BlendedColorAttachment,
    DepthAttachment,
    TransferSrc,
    TransferDst,
    /// Sampled with linear filtering (textures).
    SampledImage,
}

impl FormatUse {
    fn flag(self) -> vk::FormatFeatureFlags2 {
        use vk::FormatFeatureFlags2 as F;
        match self {
            FormatUse::StorageImage => F::STORAGE_IMAGE,
            FormatUse::ColorAttachment => F::COLOR_ATTACHMENT,
            FormatUse::BlendedColorAttachment => F::COLOR_ATTACHMENT_BLEND,
            FormatUse::DepthAttachment => F::DEPTH_STENCIL_ATTACHMENT,
            FormatUse::TransferSrc => F::TRANSFER_SRC,
            FormatUse::TransferDst => F::TRANSFER_DST,
            FormatUse::SampledImage => F::from_raw(F::SAMPLED_IMAGE.as_raw() | F::SAMPLED_IMAGE_FILTER_LINEAR.as_raw()),
        }
    }

    /// This use alone, as a [`Need::Format`] lists uses.
    pub fn alone(self) -> &'static [FormatUse] {
        match self {
            FormatUse::StorageImage => &[FormatUse::StorageImage],
            FormatUse::ColorAttachment => &[FormatUse::ColorAttachment],
            FormatUse::BlendedColorAttachment => &[FormatUse::BlendedColorAttachment],
            FormatUse::DepthAttachment => &[FormatUse::DepthAttachment],
            FormatUse::TransferSrc => &[FormatUse::TransferSrc],
            FormatUse::TransferDst => &[FormatUse::TransferDst],
            FormatUse::SampledImage => &[FormatUse::SampledImage],
        }
    }

    fn name(self) -> &'static str {
        match self {
            FormatUse::StorageImage => "storage image",
            FormatUse::ColorAttachment => "colour attachment",
            FormatUse::BlendedColorAttachment => "blended colour attachment",
            FormatUse::DepthAttachment => "depth attachment",
            FormatUse::TransferSrc => "copy source",
            FormatUse::TransferDst => "copy destination",
            FormatUse::SampledImage => "linearly filtered texture",
        }
    }
}

/// Every format illume creates images in, whose features are queried.
pub const FORMATS: [vk::Format; 10] = [
    vk::Format::R32G32B32A32_SFLOAT,
    vk::Format::R16G16B16A16_SFLOAT,
    vk::Format::R32_SFLOAT,
    vk::Format::R16G16_SNORM,
    vk::Format::R32_UINT,
    vk::Format::D32_SFLOAT,
    vk::Format::X8_D24_UNORM_PACK32,
    vk::Format::D24_UNORM_S8_UINT,
    // Textures: colour (sRGB-encoded) and data (normal maps).
    vk::Format::R8G8B8A8_SRGB,
    vk::Format::R8G8B8A8_UNORM,
];

/// Bytes per texel of each of [`FORMATS`] (0 for another format).
pub fn format_bytes(format: vk::Format) -> u64 {
    match format {
        vk::Format::R32G32B32A32_SFLOAT => 16,
        vk::Format::R16G16B16A16_SFLOAT => 8,
        vk::Format::R32_SFLOAT
        | vk::Format::R16G16_SNORM
        | vk::Format::R32_UINT
        | vk::Format::D32_SFLOAT
        | vk::Format::X8_D24_UNORM_PACK32
        | vk::Format::D24_UNORM_S8_UINT
        | vk::Format::R8G8B8A8_SRGB
        | vk::Format::R8G8B8A8_UNORM => 4,
        _ => 0,
    }
}

/// One thing a pass needs of the device.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Need {
    /// A feature, enabled at device creation.
    Feature(Feature),
    /// A format with each of these uses, optimally tiled.
    Format(vk::Format, &'static [FormatUse]),
    /// These subgroup operations in this stage.
    Subgroup(vk::ShaderStageFlags, vk::SubgroupFeatureFlags),
    /// Timestamps on the queue (timestampValidBits > 0).
    Timestamps,
}

impl fmt::Display for Need {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Need::Feature(feature) => write!(f, "the {} feature", feature.name()),
            Need::Format(format, uses) => {
                let uses: Vec<&str> = uses.iter().map(|u| u.name()).collect();
                write!(f, "{format:?} as {}", uses.join(" and "))
            }
            Need::Subgroup(stage, ops) => {
                // Basic operations come with every other kind: named only when alone.
                let mut names = Vec::new();
                for (flag, name) in
                    [(vk::SubgroupFeatureFlags::ARITHMETIC, "arithmetic"), (vk::SubgroupFeatureFlags::BALLOT, "ballot")]
                {
                    if ops.contains(flag) {
                        names.push(name);
                    }
                }
                if names.is_empty() {
                    names.push("basic");
                }
                let stage = if *stage == vk::ShaderStageFlags::COMPUTE { "compute".to_string() } else { format!("{stage:?}") };
                write!(f, "subgroup {} operations in {stage} shaders", names.join(" and "))
            }
            Need::Timestamps => write!(f, "timestamps on its graphics+compute queue (timestampValidBits > 0)"),
        }
    }
}

/// The queue family illume submits to: one that does graphics and compute.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct QueueFamily {
    pub index: u32,
    pub flags: vk::QueueFlags,
    /// 0: the queue writes no timestamps.
    pub timestamp_valid_bits: u32,
}

/// Subgroup support (Vulkan 1.1 properties).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Subgroups {
    pub size: u32,
    pub stages: vk::ShaderStageFlags,
    pub operations: vk::SubgroupFeatureFlags,
}

/// What a physical device can do, as far as illume is concerned.
#[derive(Clone)]
pub struct Capabilities {
    pub name: String,
    pub device_type: vk::PhysicalDeviceType,
    /// The driver's name and version string.
    pub driver: String,
    pub api_version: u32,
    /// The features of [`Feature::ALL`] the device has (after device creation: the ones enabled).
    pub features: Vec<Feature>,
    pub limits: vk::PhysicalDeviceLimits,
    /// maxMemoryAllocationSize (Vulkan 1.1): the largest single allocation.
    pub max_memory_allocation_size: u64,
    /// maxBufferSize (Vulkan 1.3): the largest buffer.
    pub max_buffer_size: u64,
    pub subgroups: Subgroups,
    /// The first graphics+compute queue family, if the device has one.
    pub queue: Option<QueueFamily>,
    /// The optimal-tiling features of each of [`FORMATS`].
    pub formats: Vec<(vk::Format, vk::FormatFeatureFlags2)>,
    pub memory: vk::PhysicalDeviceMemoryProperties,
    /// The real memory type behind each of `memory`'s types: the same index unless a device
    /// profile describes memory types of its own (src/vulkan/profile.rs).
    pub memory_type_backing: Vec<u32>,
    /// The device profile the capabilities were narrowed to, if any.
    pub profile: Option<String>,
}

impl fmt::Debug for Capabilities {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Capabilities").field("name", &self.name).field("features", &self.features).finish_non_exhaustive()
    }
}

impl Capabilities {
    /// Queries everything illume uses of `pd`.
    pub fn query(instance: &Instance, pd: vk::PhysicalDevice) -> Self {
        let raw = &instance.raw;
        let mut driver = vk::PhysicalDeviceDriverProperties::default();
        let mut p11 = vk::PhysicalDeviceVulkan11Properties::default();
        let mut p13 = vk::PhysicalDeviceVulkan13Properties::default();
        let mut props2 = vk::PhysicalDeviceProperties2::default().push_next(&mut driver).push_next(&mut p11).push_next(&mut p13);
        let mut f11 = vk::PhysicalDeviceVulkan11Features::default();
        let mut f12 = vk::PhysicalDeviceVulkan12Features::default();
        let mut f13 = vk::PhysicalDeviceVulkan13Features::default();
        let mut features2 = vk::PhysicalDeviceFeatures2::default().push_next(&mut f11).push_next(&mut f12).push_next(&mut f13);
        // SAFETY: `pd` was enumerated from this instance; the chained structs are locals that
        // outlive the calls. The Vulkan 1.1–1.3 structs are chained only for an API ≥ 1.3 device:
        // older drivers need not know their structure types.
        let (p, families, memory) = unsafe {
            let api = raw.get_physical_device_properties(pd).api_version;
            if api >= vk::API_VERSION_1_3 {
                raw.get_physical_device_properties2(pd, &mut props2);
                raw.get_physical_device_features2(pd, &mut features2);
            } else {
                props2.properties = raw.get_physical_device_properties(pd);
                features2.features = raw.get_physical_device_features(pd);
            }
            (
                props2.properties,
                raw.get_physical_device_queue_family_properties(pd),
                raw.get_physical_device_memory_properties(pd),
            )
        };
        let f = features2.features;
        let has = |feature| match feature {
            Feature::GeometryShader => f.geometry_shader,
            Feature::PipelineStatisticsQuery => f.pipeline_statistics_query,
            Feature::ShaderStorageImageExtendedFormats => f.shader_storage_image_extended_formats,
            Feature::FullDrawIndexUint32 => f.full_draw_index_uint32,
            Feature::DynamicRendering => f13.dynamic_rendering,
            Feature::Synchronization2 => f13.synchronization2,
            Feature::Maintenance4 => f13.maintenance4,
            Feature::SampledImageArrayDynamicIndexing => f.shader_sampled_image_array_dynamic_indexing,
        } != 0;
        let want = vk::QueueFlags::GRAPHICS | vk::QueueFlags::COMPUTE;
        let queue = families.iter().position(|q| q.queue_flags.contains(want)).map(|i| QueueFamily {
            index: i as u32,
            flags: families[i].queue_flags,
            timestamp_valid_bits: families[i].timestamp_valid_bits,
        });
        let formats = if p.api_version >= vk::API_VERSION_1_3 {
            FORMATS
                .iter()
                .map(|&format| {
                    let mut p3 = vk::FormatProperties3::default();
                    let mut props = vk::FormatProperties2::default().push_next(&mut p3);
                    // SAFETY: as above; FormatProperties3 (1.3) reports the 64-bit feature flags.
                    unsafe { raw.get_physical_device_format_properties2(pd, format, &mut props) };
                    (format, p3.optimal_tiling_features)
                })
                .collect()
        } else {
            Vec::new()
        };
        let text = |s: Result<&std::ffi::CStr, _>| s.map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
        Capabilities {
            name: text(p.device_name_as_c_str()),
            device_type: p.device_type,
            driver: format!("{} {}", text(driver.driver_name_as_c_str()), text(driver.driver_info_as_c_str())),
            api_version: p.api_version,
            features: Feature::ALL.into_iter().filter(|&f| has(f)).collect(),
            limits: p.limits,
            max_memory_allocation_size: p11.max_memory_allocation_size,
            max_buffer_size: p13.max_buffer_size,
            subgroups: Subgroups {
                size: p11.subgroup_size,
                stages: p11.subgroup_supported_stages,
                operations: p11.subgroup_supported_operations,
            },
            queue,
            formats,
            memory_type_backing: (0..memory.memory_type_count).collect(),
            memory,
            profile: None,
        }
    }

    /// Capabilities with `limits` and nothing else: no feature, format, queue or memory (unit tests
    /// of the checks that read only limits).
    #[cfg(test)]
    pub(crate) fn for_tests(name: &str, limits: vk::PhysicalDeviceLimits) -> Self {
        Capabilities {
            name: name.into(),
            device_type: vk::PhysicalDeviceType::OTHER,
            driver: String::new(),
            api_version: vk::API_VERSION_1_3,
            features: Vec::new(),
            limits,
            max_memory_allocation_size: 1 << 30,
            max_buffer_size: 1 << 30,
            subgroups: Subgroups { size: 1, stages: vk::ShaderStageFlags::COMPUTE, operations: vk::SubgroupFeatureFlags::BASIC },
            queue: None,
            formats: Vec::new(),
            memory: vk::PhysicalDeviceMemoryProperties::default(),
            memory_type_backing: Vec::new(),
            profile: None,
        }
    }

    pub fn has_feature(&self, feature: Feature) -> bool {
        self.features.contains(&feature)
    }

    /// The optimal-tiling features of `format` (empty for a format illume does not query).
    pub fn format_features(&self, format: vk::Format) -> vk::FormatFeatureFlags2 {
        self.formats.iter().find(|(f, _)| *f == format).map_or(vk::FormatFeatureFlags2::empty(), |(_, flags)| *flags)
    }

    /// Removes `uses` from `format`'s features (for a [`CapabilityFilter`]).
    pub fn remove_format_uses(&mut self, format: vk::Format, uses: &[FormatUse]) {
        for (f, flags) in &mut self.formats {
            if *f == format {
                for u in uses {
                    *flags &= !u.flag();
                }
            }
        }
    }

    pub fn has(&self, need: &Need) -> bool {
        match *need {
            Need::Feature(feature) => self.has_feature(feature),
            Need::Format(format, uses) => {
                let features = self.format_features(format);
                uses.iter().all(|u| features.contains(u.flag()))
            }
            Need::Subgroup(stage, ops) => self.subgroups.stages.contains(stage) && self.subgroups.operations.contains(ops),
            Need::Timestamps => self.queue.is_some_and(|q| q.timestamp_valid_bits > 0) && self.limits.timestamp_period > 0.0,
        }
    }

    /// The first of `needs` the device lacks, as "`what` needs Y; <device> lacks it".
    pub fn require(&self, what: &str, needs: &[Need]) -> crate::Result<()> {
        match needs.iter().find(|n| !self.has(n)) {
            Some(missing) => Err(crate::Error::Unsupported(format!("{what} needs {missing}; {} lacks it", self.name))),
            None => Ok(()),
        }
    }

    /// Takes away what `other` lacks: features and format uses it does not have, subgroup
    /// operations, memory property flags; limits no larger than its. A filter can only restrict.
    pub fn intersect(&mut self, other: &Capabilities) {
        self.features.retain(|f| other.features.contains(f));
        for (format, flags) in &mut self.formats {
            *flags &= other.format_features(*format);
        }
        self.subgroups.stages &= other.subgroups.stages;
        self.subgroups.operations &= other.subgroups.operations;
        self.max_memory_allocation_size = self.max_memory_allocation_size.min(other.max_memory_allocation_size);
        self.max_buffer_size = self.max_buffer_size.min(other.max_buffer_size);
        if let (Some(q), Some(o)) = (&mut self.queue, &other.queue) {
            q.timestamp_valid_bits = q.timestamp_valid_bits.min(o.timestamp_valid_bits);
        }
        // Every limit of the profile table: the smaller maximum, the larger alignment.
        super::profile::combine_limits(&mut self.limits, &other.limits);
        for (t, ot) in self.memory.memory_types.iter_mut().zip(other.memory.memory_types) {
            t.property_flags &= ot.property_flags;
        }
        for (h, oh) in self.memory.memory_heaps.iter_mut().zip(other.memory.memory_heaps) {
            h.size = h.size.min(oh.size);
        }
    }

    /// The memory heaps in use, as (index, heap).
    pub fn heaps(&self) -> impl Iterator<Item = (u32, &vk::MemoryHeap)> {
        self.memory.memory_heaps[..self.memory.memory_heap_count as usize].iter().enumerate().map(|(i, h)| (i as u32, h))
    }
}

/// Takes capabilities away from a device before it is created (clear a feature, remove a format's
/// use, lower a limit, drop HOST_COHERENT from the memory types), so that the engine runs as it runs
/// on a lesser device: the tests of every fallback and every "X needs Y" error use this. The result
/// is intersected with what the device has, so a filter can only restrict.
#[derive(Clone)]
pub struct CapabilityFilter(Arc<dyn Fn(&mut Capabilities) + Send + Sync>);

impl CapabilityFilter {
    pub fn new(f: impl Fn(&mut Capabilities) + Send + Sync + 'static) -> Self {
        CapabilityFilter(Arc::new(f))
    }

    pub fn apply(&self, real: &Capabilities) -> Capabilities {
        let mut restricted = real.clone();
        (self.0)(&mut restricted);
        restricted.intersect(real);
        restricted
    }
}

impl fmt::Debug for CapabilityFilter {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("CapabilityFilter(..)")
    }
}
