//! Device profiles: run illume as if on another device. A profile narrows what the real device
//! reports before anything is created, so that every choice, fallback and check the engine makes
//! follows the profile's limits, features, formats and memory types, never the driver's.
//!
//! A profile is read in the Khronos Vulkan Profiles JSON format (the format of
//! `VP_KHR_roadmap_2022` and `VP_LUNARG_minimum_requirements` in KhronosGroup/Vulkan-Profiles, and
//! of the device reports vulkan.gpuinfo.org exports). What a profile does not state is what the
//! Vulkan 1.3 specification guarantees every device, since a requirements profile lists only what
//! it raises: limits at the "Required Limits" table's values, formats with the features of the
//! "Required Format Support" tables, no optional feature, basic subgroup operations in compute
//! shaders, and no timestamps on compute and graphics queues. The empty profile is therefore the
//! spec's minimum device ([`DeviceProfile::minimum`]).
//!
//! Each effective value is the real device's combined with the profile's, so a profile can only
//! take away: the smaller of two maximums, the larger of two alignments, the features both have.
//! Memory types are the exception that is not a plain narrowing: a profile may describe its own
//! types and heaps (a discrete GPU's separate device-local heap and non-coherent host memory, say),
//! and each is backed by the first real type whose property flags include its flags. illume reads
//! `VkPhysicalDeviceMemoryProperties` under `properties` for that, with Vulkan's field names; the
//! Khronos schema has no memory section, so a gpuinfo report keeps the real memory types.

use super::capabilities::{Capabilities, Feature, FORMATS};
use crate::error::{Error, Result};
use ash::vk;
use serde_json::Value;
use std::path::Path;

/// Whether a larger value of a limit means a more capable device (`maxImageDimension2D`) or a
/// smaller one does (`minStorageBufferOffsetAlignment`, `nonCoherentAtomSize`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Bound {
    /// A maximum: the effective value is the smaller of two.
    Max,
    /// A minimum or an alignment: the effective value is the larger of two.
    Min,
}

type Limits = vk::PhysicalDeviceLimits;

/// Where one limit lives in `VkPhysicalDeviceLimits`, by its type there.
#[derive(Clone, Copy)]
pub enum Slot {
    /// A `uint32_t` limit.
    U32(fn(&mut Limits) -> &mut u32),
    /// A `VkDeviceSize` limit.
    U64(fn(&mut Limits) -> &mut u64),
    /// A `uint32_t[3]` limit (workgroup counts and sizes).
    U32x3(fn(&mut Limits) -> &mut [u32; 3]),
    /// A `uint32_t[2]` limit (viewport dimensions).
    U32x2(fn(&mut Limits) -> &mut [u32; 2]),
    /// A `VkBool32` limit, where true is the more capable device.
    Bool(fn(&mut Limits) -> &mut vk::Bool32),
}

/// One limit of `VkPhysicalDeviceLimits`: its name in the spec (and in profile JSON), which way it
/// bounds, the Vulkan 1.3 required value, and where it lives.
#[derive(Clone, Copy)]
pub struct LimitSpec {
    /// The spec's name, e.g. `maxColorAttachments`.
    pub name: &'static str,
    /// Which way the limit bounds.
    pub bound: Bound,
    /// The required value ("Required Limits"; each element for the array limits).
    pub required: [u64; 3],
    /// Its field.
    pub slot: Slot,
}

macro_rules! limits {
    ($($name:literal $kind:ident $field:ident $bound:ident [$($v:expr),+];)*) => {
        /// Every limit a profile clamps, with the value the Vulkan 1.3 specification requires of every
        /// device (its "Required Limits" table; the values that apply without optional features).
        pub const LIMITS: &[LimitSpec] = &[$({
            fn slot(l: &mut Limits) -> limits!(@ty $kind) { &mut l.$field }
            LimitSpec { name: $name, bound: Bound::$bound, required: limits!(@req $($v),+), slot: Slot::$kind(slot) }
        },)*];
    };
    (@ty U32) => { &mut u32 };
    (@ty U64) => { &mut u64 };
    (@ty U32x3) => { &mut [u32; 3] };
    (@ty U32x2) => { &mut [u32; 2] };
    (@ty Bool) => { &mut vk::Bool32 };
    (@req $a:expr) => { [$a, 0, 0] };
    (@req $a:expr, $b:expr) => { [$a, $b, 0] };
    (@req $a:expr, $b:expr, $c:expr) => { [$a, $b, $c] };
}

limits! {
    "maxImageDimension1D" U32 max_image_dimension1_d Max [4096];
    "maxImageDimension2D" U32 max_image_dimension2_d Max [4096];
    "maxImageDimension3D" U32 max_image_dimension3_d Max [256];
    "maxImageDimensionCube" U32 max_image_dimension_cube Max [4096];
    "maxImageArrayLayers" U32 max_image_array_layers Max [256];
    "maxTexelBufferElements" U32 max_texel_buffer_elements Max [65536];
    "maxUniformBufferRange" U32 max_uniform_buffer_range Max [16384];
    "maxStorageBufferRange" U32 max_storage_buffer_range Max [1 << 27];
    "maxPushConstantsSize" U32 max_push_constants_size Max [128];
    "maxMemoryAllocationCount" U32 max_memory_allocation_count Max [4096];
    "maxSamplerAllocationCount" U32 max_sampler_allocation_count Max [4000];
    "bufferImageGranularity" U64 buffer_image_granularity Min [131072];
    "maxBoundDescriptorSets" U32 max_bound_descriptor_sets Max [4];
    "maxPerStageDescriptorSamplers" U32 max_per_stage_descriptor_samplers Max [16];
    "maxPerStageDescriptorUniformBuffers" U32 max_per_stage_descriptor_uniform_buffers Max [12];
    "maxPerStageDescriptorStorageBuffers" U32 max_per_stage_descriptor_storage_buffers Max [4];
    "maxPerStageDescriptorSampledImages" U32 max_per_stage_descriptor_sampled_images Max [16];
    "maxPerStageDescriptorStorageImages" U32 max_per_stage_descriptor_storage_images Max [4];
    "maxPerStageDescriptorInputAttachments" U32 max_per_stage_descriptor_input_attachments Max [4];
    "maxPerStageResources" U32 max_per_stage_resources Max [128];
    "maxDescriptorSetSamplers" U32 max_descriptor_set_samplers Max [96];
    "maxDescriptorSetUniformBuffers" U32 max_descriptor_set_uniform_buffers Max [72];
    "maxDescriptorSetUniformBuffersDynamic" U32 max_descriptor_set_uniform_buffers_dynamic Max [8];
    "maxDescriptorSetStorageBuffers" U32 max_descriptor_set_storage_buffers Max [24];
    "maxDescriptorSetStorageBuffersDynamic" U32 max_descriptor_set_storage_buffers_dynamic Max [4];
    "maxDescriptorSetSampledImages" U32 max_descriptor_set_sampled_images Max [96];
    "maxDescriptorSetStorageImages" U32 max_descriptor_set_storage_images Max [24];
    "maxDescriptorSetInputAttachments" U32 max_descriptor_set_input_attachments Max [4];
    "maxVertexInputAttributes" U32 max_vertex_input_attributes Max [16];
    "maxVertexInputBindings" U32 max_vertex_input_bindings Max [16];
    "maxVertexInputAttributeOffset" U32 max_vertex_input_attribute_offset Max [2047];
    "maxVertexInputBindingStride" U32 max_vertex_input_binding_stride Max [2048];
    "maxVertexOutputComponents" U32 max_vertex_output_components Max [64];
    // With the geometryShader feature (which flat shading needs, and a profile may keep).
    "maxGeometryShaderInvocations" U32 max_geometry_shader_invocations Max [32];
    "maxGeometryInputComponents" U32 max_geometry_input_components Max [64];
    "maxGeometryOutputComponents" U32 max_geometry_output_components Max [64];
    "maxGeometryOutputVertices" U32 max_geometry_output_vertices Max [256];
    "maxGeometryTotalOutputComponents" U32 max_geometry_total_output_components Max [1024];
    "maxFragmentInputComponents" U32 max_fragment_input_components Max [64];
    "maxFragmentOutputAttachments" U32 max_fragment_output_attachments Max [4];
    "maxFragmentDualSrcAttachments" U32 max_fragment_dual_src_attachments Max [0];
    "maxFragmentCombinedOutputResources" U32 max_fragment_combined_output_resources Max [4];
    "maxComputeSharedMemorySize" U32 max_compute_shared_memory_size Max [16384];
    "maxComputeWorkGroupCount" U32x3 max_compute_work_group_count Max [65535, 65535, 65535];
    "maxComputeWorkGroupInvocations" U32 max_compute_work_group_invocations Max [128];
    "maxComputeWorkGroupSize" U32x3 max_compute_work_group_size Max [128, 128, 64];
    "subPixelPrecisionBits" U32 sub_pixel_precision_bits Max [4];
    "subTexelPrecisionBits" U32 sub_texel_precision_bits Max [4];
    "mipmapPrecisionBits" U32 mipmap_precision_bits Max [4];
    "maxDrawIndexedIndexValue" U32 max_draw_indexed_index_value Max [(1 << 24) - 1];
    "maxDrawIndirectCount" U32 max_draw_indirect_count Max [1];
    "maxViewports" U32 max_viewports Max [1];
    "maxViewportDimensions" U32x2 max_viewport_dimensions Max [4096, 4096];
    "minTexelBufferOffsetAlignment" U64 min_texel_buffer_offset_alignment Min [256];
    "minUniformBufferOffsetAlignment" U64 min_uniform_buffer_offset_alignment Min [256];
    "minStorageBufferOffsetAlignment" U64 min_storage_buffer_offset_alignment Min [256];
    "maxTexelOffset" U32 max_texel_offset Max [7];
    "maxTexelGatherOffset" U32 max_texel_gather_offset Max [7];
    "subPixelInterpolationOffsetBits" U32 sub_pixel_interpolation_offset_bits Max [4];
    "maxFramebufferWidth" U32 max_framebuffer_width Max [4096];
    "maxFramebufferHeight" U32 max_framebuffer_height Max [4096];
    "maxFramebufferLayers" U32 max_framebuffer_layers Max [256];
    "maxColorAttachments" U32 max_color_attachments Max [4];
    "maxSampleMaskWords" U32 max_sample_mask_words Max [1];
    "timestampComputeAndGraphics" Bool timestamp_compute_and_graphics Max [0];
    "maxClipDistances" U32 max_clip_distances Max [0];
    "maxCullDistances" U32 max_cull_distances Max [0];
    "maxCombinedClipAndCullDistances" U32 max_combined_clip_and_cull_distances Max [0];
    "discreteQueuePriorities" U32 discrete_queue_priorities Max [2];
    "optimalBufferCopyOffsetAlignment" U64 optimal_buffer_copy_offset_alignment Min [1];
    "optimalBufferCopyRowPitchAlignment" U64 optimal_buffer_copy_row_pitch_alignment Min [1];
    "nonCoherentAtomSize" U64 non_coherent_atom_size Min [256];
}

/// maxMemoryAllocationSize (Vulkan 1.1) and maxBufferSize (1.3): both required to be at least 2³⁰.
pub const REQUIRED_MAX_ALLOCATION: u64 = 1 << 30;

/// The "Required Format Support" tables' optimal-tiling features for each of illume's formats.
/// RG16_SNORM needs none (its storage use needs shaderStorageImageExtendedFormats); of the depth
/// formats the spec requires D32_SFLOAT or X8_D24_UNORM_PACK32 as depth attachments, not both, so
/// each keeps what the real device gives it (one of them is then there).
pub fn required_format_features(format: vk::Format) -> vk::FormatFeatureFlags2 {
    use vk::FormatFeatureFlags2 as F;
    let copy = F::TRANSFER_SRC | F::TRANSFER_DST | F::BLIT_SRC;
    let sampled = F::SAMPLED_IMAGE | copy;
    match format {
        vk::Format::R8G8B8A8_UNORM | vk::Format::R16G16B16A16_SFLOAT => {
            sampled
                | F::SAMPLED_IMAGE_FILTER_LINEAR
                | F::STORAGE_IMAGE
                | F::COLOR_ATTACHMENT
                | F::COLOR_ATTACHMENT_BLEND
                | F::BLIT_DST
        }
        vk::Format::R8G8B8A8_SRGB => {
            sampled | F::SAMPLED_IMAGE_FILTER_LINEAR | F::COLOR_ATTACHMENT | F::COLOR_ATTACHMENT_BLEND | F::BLIT_DST
        }
        vk::Format::R32_UINT => sampled | F::STORAGE_IMAGE | F::STORAGE_IMAGE_ATOMIC | F::COLOR_ATTACHMENT | F::BLIT_DST,
        vk::Format::R32_SFLOAT | vk::Format::R32G32B32A32_SFLOAT => {
            sampled | F::STORAGE_IMAGE | F::COLOR_ATTACHMENT | F::BLIT_DST
        }
        vk::Format::D32_SFLOAT | vk::Format::X8_D24_UNORM_PACK32 | vk::Format::D24_UNORM_S8_UINT => {
            F::DEPTH_STENCIL_ATTACHMENT | F::SAMPLED_IMAGE | copy
        }
        _ => F::empty(),
    }
}

/// A device description the real device is narrowed to.
#[derive(Clone, Debug, PartialEq)]
pub struct DeviceProfile {
    /// Its name: `minimum`, or the profile's name in its file.
    pub name: String,
    /// The limits it states, by spec name (the rest are the required values).
    limits: Vec<(String, Value)>,
    /// The features it states as supported (names as in the spec); any other is absent.
    features: Vec<String>,
    /// maxMemoryAllocationSize and maxBufferSize, where stated.
    max_memory_allocation_size: Option<u64>,
    max_buffer_size: Option<u64>,
    /// Subgroup stages and operations, where stated.
    subgroup_stages: Option<vk::ShaderStageFlags>,
    subgroup_operations: Option<vk::SubgroupFeatureFlags>,
    /// The optimal-tiling features of the formats it lists.
    formats: Vec<(vk::Format, vk::FormatFeatureFlags2)>,
    /// The first graphics+compute queue family's timestampValidBits, where stated.
    timestamp_valid_bits: Option<u32>,
    /// Its own memory types and heaps, where stated.
    memory: Option<ProfileMemory>,
}

/// A profile's memory heaps (size, flags) and types (flags, heap index).
#[derive(Clone, Debug, PartialEq)]
struct ProfileMemory {
    heaps: Vec<(u64, vk::MemoryHeapFlags)>,
    types: Vec<(vk::MemoryPropertyFlags, u32)>,
}

/// The features illume may use that the minimum profile keeps, because without them a part of
/// illume is not there at all instead of drawn another way: flat shading reads gl_PrimitiveID in its
/// fragment shader (the SPIR-V Geometry capability). Every other optional feature has a fallback,
/// and the minimum takes it away.
pub const MINIMUM_KEEPS: [Feature; 1] = [Feature::GeometryShader];

/// The features Vulkan 1.3 requires of every device, which no profile takes away (the Vulkan
/// layer records with them: src/vulkan/device.rs, LAYER_FEATURES).
pub const REQUIRED_FEATURES: [Feature; 3] = [Feature::DynamicRendering, Feature::Synchronization2, Feature::Maintenance4];

impl DeviceProfile {
    /// The Vulkan 1.3 minimum device: every limit at its required value, the formats' required
    /// features, no optional feature but [`MINIMUM_KEEPS`], basic subgroup operations, no
    /// timestamps. Memory stays the real device's.
    pub fn minimum() -> Self {
        DeviceProfile {
            name: "minimum".into(),
            limits: Vec::new(),
            features: MINIMUM_KEEPS.iter().map(|f| f.name().to_string()).collect(),
            max_memory_allocation_size: None,
            max_buffer_size: None,
            subgroup_stages: None,
            subgroup_operations: None,
            formats: Vec::new(),
            timestamp_valid_bits: None,
            memory: None,
        }
    }

    /// `minimum`, or a Khronos Vulkan Profiles JSON file.
    pub fn from_arg(arg: &str) -> Result<Self> {
        if arg == "minimum" {
            return Ok(DeviceProfile::minimum());
        }
        DeviceProfile::from_file(Path::new(arg))
    }

    /// Reads a profile file (at most 16 MiB: gpuinfo reports are a few hundred KiB).
    pub fn from_file(path: &Path) -> Result<Self> {
        let bad = |message: String| Error::Options(format!("device profile {}: {message}", path.display()));
        let meta = std::fs::metadata(path).map_err(|e| bad(io_words(&e)))?;
        if !meta.is_file() {
            return Err(bad("not a regular file".into()));
        }
        if meta.len() > 16 << 20 {
            return Err(bad(format!("{} bytes; a device profile is at most 16 MiB", meta.len())));
        }
        let text = std::fs::read_to_string(path).map_err(|e| bad(io_words(&e)))?;
        let fallback = path.file_stem().map_or("profile".into(), |s| s.to_string_lossy().into_owned());
        DeviceProfile::from_json(&text, &fallback).map_err(bad)
    }

    /// Parses the Khronos Vulkan Profiles JSON `text`: every capability block the file's first
    /// profile lists (all of them when it lists none), merged. `fallback` names the profile when the
    /// file names none.
    pub fn from_json(text: &str, fallback: &str) -> std::result::Result<Self, String> {
        let root: Value =
            serde_json::from_str(text).map_err(|e| format!("not valid JSON (line {}, column {})", e.line(), e.column()))?;
        let caps = root.get("capabilities").and_then(Value::as_object).ok_or("no \"capabilities\" object")?;
        let (name, listed) = match root.get("profiles").and_then(Value::as_object).and_then(|p| p.iter().next()) {
            Some((name, p)) => {
                // Each entry names a block, or lists alternatives of which the first is taken.
                let listed: Vec<String> = p
                    .get("capabilities")
                    .and_then(Value::as_array)
                    .map(|a| {
                        a.iter()
                            .filter_map(|c| c.as_str().or_else(|| c.as_array().and_then(|v| v.first()).and_then(Value::as_str)))
                            .map(String::from)
                            .collect()
                    })
                    .unwrap_or_default();
                (name.clone(), listed)
            }
            None => (fallback.to_string(), Vec::new()),
        };
        let mut profile = DeviceProfile { name, ..DeviceProfile::minimum() };
        profile.features.clear();
        for (block_name, block) in caps {
            if !listed.is_empty() && !listed.contains(block_name) {
                continue;
            }
            profile.read_block(block).map_err(|e| format!("capability block \"{block_name}\": {e}"))?;
        }
        Ok(profile)
    }

    fn read_block(&mut self, block: &Value) -> std::result::Result<(), String> {
        if let Some(features) = block.get("features").and_then(Value::as_object) {
            for fields in features.values().filter_map(Value::as_object) {
                for (name, on) in fields {
                    if on.as_bool() == Some(true) && !self.features.contains(name) {
                        self.features.push(name.clone());
                    }
                }
            }
        }
        if let Some(props) = block.get("properties").and_then(Value::as_object) {
            for (structure, fields) in props {
                let fields = fields.as_object().ok_or_else(|| format!("{structure} is not an object"))?;
                match structure.as_str() {
                    "VkPhysicalDeviceProperties" => {
                        if let Some(limits) = fields.get("limits").and_then(Value::as_object) {
                            for (name, value) in limits {
                                self.limits.retain(|(n, _)| n != name);
                                self.limits.push((name.clone(), value.clone()));
                            }
                        }
                    }
                    "VkPhysicalDeviceVulkan11Properties" | "VkPhysicalDeviceSubgroupProperties" => {
                        for (key, value) in fields {
                            match key.as_str() {
                                "subgroupSupportedStages" | "supportedStages" => {
                                    self.subgroup_stages = Some(vk::ShaderStageFlags::from_raw(flags(value, STAGE_BITS)?))
                                }
                                "subgroupSupportedOperations" | "supportedOperations" => {
                                    self.subgroup_operations =
                                        Some(vk::SubgroupFeatureFlags::from_raw(flags(value, SUBGROUP_BITS)?))
                                }
                                "maxMemoryAllocationSize" => self.max_memory_allocation_size = Some(number(value, key)?),
                                _ => {}
                            }
                        }
                    }
                    "VkPhysicalDeviceMaintenance3Properties" => {
                        if let Some(v) = fields.get("maxMemoryAllocationSize") {
                            self.max_memory_allocation_size = Some(number(v, "maxMemoryAllocationSize")?);
                        }
                    }
                    "VkPhysicalDeviceVulkan13Properties" | "VkPhysicalDeviceMaintenance4Properties" => {
                        if let Some(v) = fields.get("maxBufferSize") {
                            self.max_buffer_size = Some(number(v, "maxBufferSize")?);
                        }
                    }
                    "VkPhysicalDeviceMemoryProperties" => self.memory = Some(read_memory(fields)?),
                    _ => {}
                }
            }
        }
        if let Some(formats) = block.get("formats").and_then(Value::as_object) {
            for (name, props) in formats {
                let Some(&format) = FORMATS.iter().find(|f| format!("VK_FORMAT_{f:?}") == *name) else { continue };
                let mut features = 0u64;
                for structure in ["VkFormatProperties", "VkFormatProperties3"] {
                    if let Some(list) = props.get(structure).and_then(|p| p.get("optimalTilingFeatures")) {
                        features |= flags(list, FORMAT_BITS)? as u64;
                        features |= flags64(list, FORMAT_BITS)?;
                    }
                }
                self.formats.retain(|(f, _)| *f != format);
                self.formats.push((format, vk::FormatFeatureFlags2::from_raw(features)));
            }
        }
        if let Some(families) = block.get("queueFamiliesProperties").and_then(Value::as_array) {
            for family in families {
                let Some(q) = family.get("VkQueueFamilyProperties") else { continue };
                let queue_flags = q.get("queueFlags").map(|f| flags(f, QUEUE_BITS)).transpose()?.unwrap_or(0);
                if queue_flags & 0x3 == 0x3 {
                    let bits = q.get("timestampValidBits").map(|v| number(v, "timestampValidBits")).transpose()?;
                    self.timestamp_valid_bits = Some(bits.unwrap_or(0) as u32);
                    break;
                }
            }
        }
        Ok(())
    }

    /// The value a limit takes under this profile, before the real device is taken into account.
    fn stated(&self, limit: &LimitSpec) -> std::result::Result<[u64; 3], String> {
        let Some((_, value)) = self.limits.iter().find(|(n, _)| n == limit.name) else { return Ok(limit.required) };
        let mut out = limit.required;
        match value {
            Value::Array(items) => {
                for (o, v) in out.iter_mut().zip(items) {
                    *o = number(v, limit.name)?;
                }
            }
            Value::Bool(b) => out[0] = *b as u64,
            v => out[0] = number(v, limit.name)?,
        }
        Ok(out)
    }

    /// `real` as this profile narrows it. A limit the profile states beyond the real device stays
    /// the real device's: a profile can describe a larger GPU, but illume runs on the one it has.
    pub fn apply(&self, real: &Capabilities) -> Result<Capabilities> {
        let mut caps = real.clone();
        let wrong = |e: String| Error::Options(format!("device profile {}: {e}", self.name));
        let mut stated = vk::PhysicalDeviceLimits::default();
        for limit in LIMITS {
            let values = self.stated(limit).map_err(wrong)?;
            write(&mut stated, limit, values);
        }
        caps.limits = stated;
        combine_limits(&mut caps.limits, &real.limits);
        caps.limits.timestamp_period = real.limits.timestamp_period;
        caps.features.retain(|f| REQUIRED_FEATURES.contains(f) || self.features.iter().any(|n| n == f.name()));
        caps.max_memory_allocation_size =
            self.max_memory_allocation_size.unwrap_or(REQUIRED_MAX_ALLOCATION).min(real.max_memory_allocation_size);
        caps.max_buffer_size = self.max_buffer_size.unwrap_or(REQUIRED_MAX_ALLOCATION).min(real.max_buffer_size);
        // The spec requires compute among the stages and basic operations; a profile says more.
        caps.subgroups.stages &= self.subgroup_stages.unwrap_or(vk::ShaderStageFlags::COMPUTE);
        caps.subgroups.operations &= self.subgroup_operations.unwrap_or(vk::SubgroupFeatureFlags::BASIC);
        for (format, features) in &mut caps.formats {
            let listed = self.formats.iter().find(|(f, _)| f == format).map(|(_, flags)| *flags);
            *features &= listed.unwrap_or_else(|| required_format_features(*format));
        }
        if let Some(q) = &mut caps.queue {
            let timestamps = caps.limits.timestamp_compute_and_graphics != 0;
            let bits = self.timestamp_valid_bits.unwrap_or(if timestamps { 64 } else { 0 });
            q.timestamp_valid_bits = q.timestamp_valid_bits.min(bits);
        }
        if let Some(memory) = &self.memory {
            map_memory(&mut caps, real, memory).map_err(wrong)?;
        }
        caps.profile = Some(self.name.clone());
        Ok(caps)
    }
}

/// Sets `limit` in `limits` to `values`.
fn write(limits: &mut Limits, limit: &LimitSpec, values: [u64; 3]) {
    let clamp32 = |v: u64| v.min(u32::MAX as u64) as u32;
    match limit.slot {
        Slot::U32(f) => *f(limits) = clamp32(values[0]),
        Slot::U64(f) => *f(limits) = values[0],
        Slot::U32x3(f) => *f(limits) = [clamp32(values[0]), clamp32(values[1]), clamp32(values[2])],
        Slot::U32x2(f) => *f(limits) = [clamp32(values[0]), clamp32(values[1])],
        Slot::Bool(f) => *f(limits) = (values[0] != 0) as vk::Bool32,
    }
}

/// Sets every limit of [`LIMITS`] in `limits` to the value the spec requires of every device
/// (what a [`crate::vulkan::CapabilityFilter`] takes to run as the minimum device's limits alone).
pub fn set_required_limits(limits: &mut Limits) {
    for limit in LIMITS {
        write(limits, limit, limit.required);
    }
}

/// Reads `limit` from `limits`.
pub fn read(limits: &Limits, limit: &LimitSpec) -> [u64; 3] {
    let mut copy = *limits;
    match limit.slot {
        Slot::U32(f) => [*f(&mut copy) as u64, 0, 0],
        Slot::U64(f) => [*f(&mut copy), 0, 0],
        Slot::U32x3(f) => f(&mut copy).map(u64::from),
        Slot::U32x2(f) => {
            let [a, b] = *f(&mut copy);
            [a as u64, b as u64, 0]
        }
        Slot::Bool(f) => [*f(&mut copy) as u64, 0, 0],
    }
}

/// Narrows every limit of [`LIMITS`] in `limits` by `other`: the smaller maximum, the larger
/// alignment.
pub fn combine_limits(limits: &mut Limits, other: &Limits) {
    for limit in LIMITS {
        let (a, b) = (read(limits, limit), read(other, limit));
        let mut out = [0; 3];
        for i in 0..3 {
            out[i] = match limit.bound {
                Bound::Max => a[i].min(b[i]),
                Bound::Min => a[i].max(b[i]),
            };
        }
        write(limits, limit, out);
    }
}

/// Backs each of the profile's memory types by the first real type whose flags include its own,
/// and makes the profile's types and heaps the effective ones.
fn map_memory(caps: &mut Capabilities, real: &Capabilities, memory: &ProfileMemory) -> std::result::Result<(), String> {
    let mut props = vk::PhysicalDeviceMemoryProperties::default();
    let mut backing = Vec::new();
    if memory.heaps.len() > vk::MAX_MEMORY_HEAPS || memory.types.len() > vk::MAX_MEMORY_TYPES {
        return Err("more memory heaps or types than Vulkan allows".into());
    }
    props.memory_heap_count = memory.heaps.len() as u32;
    for (i, &(size, flags)) in memory.heaps.iter().enumerate() {
        props.memory_heaps[i] = vk::MemoryHeap { size, flags };
    }
    for &(flags, heap) in &memory.types {
        if heap >= props.memory_heap_count {
            return Err(format!("a memory type names heap {heap}, and there are {}", props.memory_heap_count));
        }
        let found =
            (0..real.memory.memory_type_count).find(|&i| real.memory.memory_types[i as usize].property_flags.contains(flags));
        let Some(found) = found else {
            log::warn!("device profile memory type {flags:?}: the device has no memory type with those flags; left out");
            continue;
        };
        // A heap is no larger than the real heap behind it.
        let real_heap = real.memory.memory_heaps[real.memory.memory_types[found as usize].heap_index as usize].size;
        let h = &mut props.memory_heaps[heap as usize];
        h.size = h.size.min(real_heap);
        props.memory_types[backing.len()] = vk::MemoryType { property_flags: flags, heap_index: heap };
        backing.push(found);
    }
    if backing.is_empty() {
        return Err("none of its memory types exists on this device".into());
    }
    props.memory_type_count = backing.len() as u32;
    caps.memory = props;
    caps.memory_type_backing = backing;
    Ok(())
}

fn read_memory(fields: &serde_json::Map<String, Value>) -> std::result::Result<ProfileMemory, String> {
    let list = |key: &str| fields.get(key).and_then(Value::as_array).cloned().unwrap_or_default();
    let heaps = list("memoryHeaps")
        .iter()
        .map(|h| {
            let size = number(h.get("size").ok_or("a memory heap without a size")?, "size")?;
            let flags = h.get("flags").map(|f| flags(f, HEAP_BITS)).transpose()?.unwrap_or(0);
            Ok((size, vk::MemoryHeapFlags::from_raw(flags)))
        })
        .collect::<std::result::Result<Vec<_>, String>>()?;
    let types = list("memoryTypes")
        .iter()
        .map(|t| {
            let flags = t.get("propertyFlags").map(|f| flags(f, MEMORY_BITS)).transpose()?.unwrap_or(0);
            let heap = number(t.get("heapIndex").ok_or("a memory type without a heapIndex")?, "heapIndex")?;
            Ok((vk::MemoryPropertyFlags::from_raw(flags), heap as u32))
        })
        .collect::<std::result::Result<Vec<_>, String>>()?;
    Ok(ProfileMemory { heaps, types })
}

/// An I/O error in plain words.
fn io_words(e: &std::io::Error) -> String {
    match e.kind() {
        std::io::ErrorKind::NotFound => "no such file".into(),
        std::io::ErrorKind::PermissionDenied => "permission denied".into(),
        _ => e.to_string(),
    }
}

/// A non-negative integer (profiles write large sizes as numbers).
fn number(v: &Value, what: &str) -> std::result::Result<u64, String> {
    v.as_u64()
        .or_else(|| v.as_f64().filter(|f| f.is_finite() && *f >= 0.0).map(|f| f as u64))
        .or_else(|| v.as_bool().map(u64::from))
        .ok_or_else(|| format!("{what} is not a non-negative number"))
}

/// Flag names (`VK_..._BIT`) and their values, for the flags a profile may list.
type FlagNames = &'static [(&'static str, u64)];

const STAGE_BITS: FlagNames = &[
    ("VK_SHADER_STAGE_VERTEX_BIT", 0x1),
    ("VK_SHADER_STAGE_TESSELLATION_CONTROL_BIT", 0x2),
    ("VK_SHADER_STAGE_TESSELLATION_EVALUATION_BIT", 0x4),
    ("VK_SHADER_STAGE_GEOMETRY_BIT", 0x8),
    ("VK_SHADER_STAGE_FRAGMENT_BIT", 0x10),
    ("VK_SHADER_STAGE_COMPUTE_BIT", 0x20),
];
const SUBGROUP_BITS: FlagNames = &[
    ("VK_SUBGROUP_FEATURE_BASIC_BIT", 0x1),
    ("VK_SUBGROUP_FEATURE_VOTE_BIT", 0x2),
    ("VK_SUBGROUP_FEATURE_ARITHMETIC_BIT", 0x4),
    ("VK_SUBGROUP_FEATURE_BALLOT_BIT", 0x8),
    ("VK_SUBGROUP_FEATURE_SHUFFLE_BIT", 0x10),
    ("VK_SUBGROUP_FEATURE_SHUFFLE_RELATIVE_BIT", 0x20),
    ("VK_SUBGROUP_FEATURE_CLUSTERED_BIT", 0x40),
    ("VK_SUBGROUP_FEATURE_QUAD_BIT", 0x80),
];
const QUEUE_BITS: FlagNames = &[
    ("VK_QUEUE_GRAPHICS_BIT", 0x1),
    ("VK_QUEUE_COMPUTE_BIT", 0x2),
    ("VK_QUEUE_TRANSFER_BIT", 0x4),
    ("VK_QUEUE_SPARSE_BINDING_BIT", 0x8),
];
const HEAP_BITS: FlagNames = &[("VK_MEMORY_HEAP_DEVICE_LOCAL_BIT", 0x1), ("VK_MEMORY_HEAP_MULTI_INSTANCE_BIT", 0x2)];
const MEMORY_BITS: FlagNames = &[
    ("VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT", 0x1),
    ("VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT", 0x2),
    ("VK_MEMORY_PROPERTY_HOST_COHERENT_BIT", 0x4),
    ("VK_MEMORY_PROPERTY_HOST_CACHED_BIT", 0x8),
    ("VK_MEMORY_PROPERTY_LAZILY_ALLOCATED_BIT", 0x10),
];
/// The format features illume asks for, in both spellings (VkFormatFeatureFlagBits and
/// VkFormatFeatureFlagBits2, whose low bits are the same).
const FORMAT_BITS: FlagNames = &[
    ("SAMPLED_IMAGE_BIT", 0x1),
    ("STORAGE_IMAGE_BIT", 0x2),
    ("STORAGE_IMAGE_ATOMIC_BIT", 0x4),
    ("COLOR_ATTACHMENT_BIT", 0x80),
    ("COLOR_ATTACHMENT_BLEND_BIT", 0x100),
    ("DEPTH_STENCIL_ATTACHMENT_BIT", 0x200),
    ("BLIT_SRC_BIT", 0x400),
    ("BLIT_DST_BIT", 0x800),
    ("SAMPLED_IMAGE_FILTER_LINEAR_BIT", 0x1000),
    ("TRANSFER_SRC_BIT", 0x4000),
    ("TRANSFER_DST_BIT", 0x8000),
    ("STORAGE_READ_WITHOUT_FORMAT_BIT", 0x8000_0000),
    ("STORAGE_WRITE_WITHOUT_FORMAT_BIT", 0x1_0000_0000),
];

/// Flags given as a number or a list of names. Format feature names may carry the
/// `VK_FORMAT_FEATURE_` or `VK_FORMAT_FEATURE_2_` prefix; names illume never asks about are skipped.
fn flags(v: &Value, names: FlagNames) -> std::result::Result<u32, String> {
    flags64(v, names).map(|f| f as u32)
}

fn flags64(v: &Value, names: FlagNames) -> std::result::Result<u64, String> {
    match v {
        Value::Number(_) => number(v, "a flags value"),
        Value::Array(items) => Ok(items
            .iter()
            .filter_map(Value::as_str)
            .filter_map(|s| {
                let s = s.strip_prefix("VK_FORMAT_FEATURE_2_").or_else(|| s.strip_prefix("VK_FORMAT_FEATURE_")).unwrap_or(s);
                names.iter().find(|(n, _)| *n == s).map(|(_, bit)| *bit)
            })
            .fold(0, |a, b| a | b)),
        _ => Err("flags are neither a number nor a list of names".into()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_limit_is_named_once_and_the_table_sets_what_it_reads() {
        let mut names: Vec<&str> = LIMITS.iter().map(|l| l.name).collect();
        names.sort_unstable();
        let before = names.len();
        names.dedup();
        assert_eq!(names.len(), before, "a limit is listed twice");
        let mut limits = Limits::default();
        for (i, limit) in LIMITS.iter().enumerate() {
            let v = [i as u64 + 1, i as u64 + 2, i as u64 + 3];
            write(&mut limits, limit, v);
            let back = read(&limits, limit);
            match limit.slot {
                Slot::Bool(_) => assert_eq!(back[0], 1),
                Slot::U32(_) | Slot::U64(_) => assert_eq!(back[0], v[0], "{}", limit.name),
                Slot::U32x2(_) => assert_eq!(back[..2], v[..2], "{}", limit.name),
                Slot::U32x3(_) => assert_eq!(back, v, "{}", limit.name),
            }
        }
    }

    #[test]
    fn the_minimum_combines_with_a_large_device_to_the_required_values() {
        let mut big = Limits::default();
        for limit in LIMITS {
            let v = match limit.bound {
                Bound::Max => [1 << 31; 3],
                Bound::Min => [1; 3],
            };
            write(&mut big, limit, v);
        }
        let mut minimum = Limits::default();
        set_required_limits(&mut minimum);
        combine_limits(&mut minimum, &big);
        assert_eq!(minimum.max_color_attachments, 4);
        assert_eq!(minimum.max_per_stage_descriptor_storage_buffers, 4);
        assert_eq!(minimum.max_compute_work_group_invocations, 128);
        assert_eq!(minimum.min_storage_buffer_offset_alignment, 256);
        assert_eq!(minimum.max_compute_work_group_size, [128, 128, 64]);
        assert_eq!(minimum.timestamp_compute_and_graphics, 0);
    }

    #[test]
    fn a_profile_file_states_limits_features_formats_and_memory() {
        let json = r#"{
            "profiles": { "VP_TEST": { "capabilities": ["a"] } },
            "capabilities": {
                "a": {
                    "features": { "VkPhysicalDeviceFeatures": { "geometryShader": true, "fullDrawIndexUint32": false } },
                    "properties": {
                        "VkPhysicalDeviceProperties": { "limits": { "maxColorAttachments": 8, "maxComputeWorkGroupCount": [100, 200, 300] } },
                        "VkPhysicalDeviceMemoryProperties": {
                            "memoryHeaps": [ { "size": 1024, "flags": ["VK_MEMORY_HEAP_DEVICE_LOCAL_BIT"] } ],
                            "memoryTypes": [ { "propertyFlags": ["VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT"], "heapIndex": 0 } ]
                        }
                    },
                    "formats": { "VK_FORMAT_R32_UINT": { "VkFormatProperties": { "optimalTilingFeatures": ["VK_FORMAT_FEATURE_STORAGE_IMAGE_BIT"] } } }
                },
                "b": { "features": { "VkPhysicalDeviceFeatures": { "pipelineStatisticsQuery": true } } }
            }
        }"#;
        let p = DeviceProfile::from_json(json, "x").unwrap();
        assert_eq!(p.name, "VP_TEST");
        assert_eq!(p.features, ["geometryShader"], "only the listed block, only features set true");
        let count = LIMITS.iter().find(|l| l.name == "maxComputeWorkGroupCount").unwrap();
        assert_eq!(p.stated(count).unwrap(), [100, 200, 300]);
        let attachments = LIMITS.iter().find(|l| l.name == "maxColorAttachments").unwrap();
        assert_eq!(p.stated(attachments).unwrap()[0], 8);
        let storage = LIMITS.iter().find(|l| l.name == "maxPerStageDescriptorStorageBuffers").unwrap();
        assert_eq!(p.stated(storage).unwrap()[0], 4, "an unstated limit is the required value");
        assert_eq!(p.formats, [(vk::Format::R32_UINT, vk::FormatFeatureFlags2::STORAGE_IMAGE)]);
        assert_eq!(p.memory.as_ref().unwrap().types, [(vk::MemoryPropertyFlags::DEVICE_LOCAL, 0)]);
    }

    #[test]
    fn the_minimum_profile_file_is_the_built_in_minimum_written_out() {
        let file = DeviceProfile::from_json(include_str!("../../assets/device-profiles/minimum.json"), "x").unwrap();
        let builtin = DeviceProfile::minimum();
        for limit in LIMITS {
            assert_eq!(file.stated(limit).unwrap(), builtin.stated(limit).unwrap(), "{}", limit.name);
        }
        let mut features = file.features.clone();
        features.retain(|n| !REQUIRED_FEATURES.iter().any(|f| f.name() == n));
        assert_eq!(features, builtin.features);
        assert_eq!(file.max_memory_allocation_size, Some(REQUIRED_MAX_ALLOCATION));
        assert_eq!(file.max_buffer_size, Some(REQUIRED_MAX_ALLOCATION));
        assert_eq!(file.subgroup_operations, Some(vk::SubgroupFeatureFlags::BASIC));
        assert_eq!(file.subgroup_stages, Some(vk::ShaderStageFlags::COMPUTE));
        assert!(file.formats.is_empty() && file.memory.is_none() && file.timestamp_valid_bits.is_none());
    }

    #[test]
    fn the_discrete_gpu_profile_has_non_coherent_memory_and_a_separate_device_local_heap() {
        let p = DeviceProfile::from_json(include_str!("../../assets/device-profiles/discrete-gpu.json"), "x").unwrap();
        let memory = p.memory.as_ref().unwrap();
        assert_eq!(memory.heaps.len(), 3);
        assert!(memory.heaps[0].1.contains(vk::MemoryHeapFlags::DEVICE_LOCAL) && memory.heaps[1].1.is_empty());
        use vk::MemoryPropertyFlags as F;
        assert!(memory.types.iter().any(|(f, _)| f.contains(F::HOST_CACHED) && !f.contains(F::HOST_COHERENT)));
        assert_eq!(p.timestamp_valid_bits, Some(64));
        assert_eq!(p.formats.len(), FORMATS.len());
        let blend = p.formats.iter().find(|(f, _)| *f == vk::Format::R32G32B32A32_SFLOAT).unwrap().1;
        assert!(blend.contains(vk::FormatFeatureFlags2::COLOR_ATTACHMENT_BLEND));
    }

    #[test]
    fn malformed_profiles_are_plain_one_line_errors() {
        for (text, words) in [
            ("{", "not valid JSON"),
            ("[]", "no \"capabilities\""),
            (
                r#"{"capabilities":{"a":{"properties":{"VkPhysicalDeviceMemoryProperties":{"memoryHeaps":[{"flags":1}]}}}}}"#,
                "without a size",
            ),
        ] {
            let e = DeviceProfile::from_json(text, "x").unwrap_err();
            assert!(e.contains(words) && !e.contains('\n'), "{e}");
        }
    }
}
