//! What each pass needs of the device, and what a frame does where the device lacks it: the one
//! place where capabilities (src/vulkan/capabilities.rs) become choices. The passes read the
//! choices ([`DeviceChoices`], made once per context) and check their needs against the device
//! with `Capabilities::require`, which names the pass and the missing capability.
//!
//! | need | who | without it |
//! |---|---|---|
//! | `geometryShader` | flat shading (gl_PrimitiveID in the raster pass's fragment shader) | "flat shading needs the geometryShader feature" |
//! | D32_SFLOAT depth attachment | the G-buffer and colour raster passes | D24 (X8_D24_UNORM_PACK32, else D24_UNORM_S8_UINT) |
//! | RG16_SNORM storage + colour attachment, `shaderStorageImageExtendedFormats` | octahedral normals | f16 normals (RGBA16F) |
//! | subgroup ballot in compute | subgroupBroadcastFirst in the lighting and tile culling passes | their variants without subgroup operations |
//! | subgroup arithmetic + ballot in compute | in-pass culling (its tile-bounds reduction) | "in-pass culling needs subgroup arithmetic …" |
//! | timestamps on the queue | per-pass GPU times | one host wall-clock time for the frame |
//! | `pipelineStatisticsQuery` | invocation counts per pass | none reported |
//! | `shaderSampledImageArrayDynamicIndexing` | none: each material-input draw binds its material's own textures, indexed by constants (material_inputs.glsl) | (not requested) |
//! | `fullDrawIndexUint32` | index values past maxDrawIndexedIndexValue | "… needs index values up to …" |
//! | maxStorageBufferRange | the surface lighting and colour raster passes' buffers | bound in windows (passes/windows.rs) |
//! | maxComputeWorkGroupCount | every dispatch | the grid in pieces, one vkCmdDispatch each with its offset pushed (Pipeline::pieces) |
//! | maxMemoryAllocationSize, heap sizes | every image and buffer | "X needs N, the device allows M per allocation" |
//! | maxPerStageDescriptorStorageBuffers ≥ 6 | surface lighting (flat: 5, Gouraud: 4, one more with material inputs; the guarantee is 4) | materials (and lights) from uniform blocks ([`surface_fetch`]); past 256 materials, or flat with material inputs past 170 lights: "… needs 6 storage buffers per shader stage …" |
//! | maxComputeWorkGroupInvocations ≥ 256 | the lighting pass's 64×4 strips and 16×16 tiles | narrower strips, a tile in workgroups of fewer rows ([`narrow_strip`], [`tile_rows`]) |
//! | maxPerStageDescriptorStorageImages ≥ 6 | the lighting pass with material inputs (G-buffer, lit image, tint, glow) | none needed: tint and glow are always read as sampled images (texelFetch), 4 storage images |
//! | maxColorAttachments, maxFragmentOutputAttachments ≥ 6 (5 without mesh ids), maxFragmentCombinedOutputResources | the G-buffer with material inputs and mesh ids | the G-buffer in two draws, the second at EQUAL depth for tint, glow and mesh ids (`GBufferDraws`, passes/gbuffer.rs) |
//! | COLOR_ATTACHMENT_BLEND on R32G32B32A32_SFLOAT | alpha-blended meshes drawn into the lit image | blended into an RGBA16F layer, composited by a compute pass (`BlendTarget`, passes/raster_color.rs); within 1/255 |
//! | maxImageDimension2D ≥ a texture's side | textures | halved on upload until they fit, one warning (resources/textures.rs) |
//! | maxImageDimension2D, maxFramebufferWidth/Height ≥ the image size | every frame | "resolution W×H exceeds the device's maximum image side" |
//! | maxMemoryAllocationCount, maxSamplerAllocationCount | every allocation and sampler | "X needs allocation N; … allows M at once" (vulkan/memory.rs, sampler.rs) |
//! | descriptor pool sizes | every frame's sets | pools counted as a strict driver counts them, grown to the largest frame (vulkan/descriptors.rs) |

use super::lighting::{NARROW_STRIP, STRIP_ROWS};
use crate::error::Result;
use crate::gbuffer_layout::{GBufferLayout, NormalEncoding};
use crate::gpu::interface::TILE;
use crate::options::ShadingMethod;
use crate::vulkan::query::TimingSource;
use crate::vulkan::{Capabilities, Feature, FormatUse, Need};
use ash::vk;

use FormatUse::{ColorAttachment, DepthAttachment, StorageImage, TransferDst, TransferSrc};

// The G-buffer's images declare their needs in gbuffer_layout.rs (GBufferLayout::needs).

/// Flat shading reads gl_PrimitiveID in the colour raster pass's fragment shader, which SPIR-V
/// puts under the Geometry capability.
pub const FLAT_SHADING: &[Need] = &[Need::Feature(Feature::GeometryShader)];

/// The lighting and tile culling passes load lights and tile-list words at subgroup-uniform indices
/// through subgroupBroadcastFirst (ballot), which lets lavapipe load them once per SIMD batch.
pub const SUBGROUP_BROADCAST: &[Need] =
    &[Need::Subgroup(vk::ShaderStageFlags::COMPUTE, vk::SubgroupFeatureFlags::from_raw(0x1 | 0x8))];

/// In-pass culling reduces each tile's bounds with subgroupMin/Max (arithmetic) and loads with
/// subgroupBroadcastFirst (ballot). There is no variant without them.
pub const IN_PASS_CULLING: &[Need] =
    &[Need::Subgroup(vk::ShaderStageFlags::COMPUTE, vk::SubgroupFeatureFlags::from_raw(0x1 | 0x4 | 0x8))];

/// Per-pass GPU times.
pub const PASS_TIMESTAMPS: &[Need] = &[Need::Timestamps];

/// The lit image: written by the lighting pass, drawn into by the colour raster pass, cleared
/// where there is no geometry, copied out.
pub const LIT_IMAGE: &[Need] =
    &[Need::Format(vk::Format::R32G32B32A32_SFLOAT, &[StorageImage, ColorAttachment, TransferSrc, TransferDst])];

/// The depth formats, best first. Reversed-Z keeps D32_SFLOAT's precision nearly constant with
/// distance; with D24's fixed point it is no better than standard Z (the G-buffer's positions do not
/// come from it, so only which surface is in front is at stake, where surfaces nearly touch).
/// Vulkan guarantees one of the first two.
pub const DEPTH_FORMATS: [vk::Format; 3] =
    [vk::Format::D32_SFLOAT, vk::Format::X8_D24_UNORM_PACK32, vk::Format::D24_UNORM_S8_UINT];

/// Every feature a frame may use beyond the Vulkan layer's own: the context creates its device with
/// those of them the device has.
pub const FEATURES: [Feature; 4] = [
    Feature::GeometryShader,
    Feature::PipelineStatisticsQuery,
    Feature::ShaderStorageImageExtendedFormats,
    Feature::FullDrawIndexUint32,
];

/// Whether the lighting and tile culling passes use subgroup operations: their shader variant.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize)]
pub enum SubgroupOps {
    /// The variants written with subgroup operations (the default where the device has them).
    Used,
    /// The variants without any: plain loads, no in-pass culling.
    None,
}

impl SubgroupOps {
    /// The SUBGROUPS macro value of the variant.
    pub fn code(self) -> u32 {
        use crate::gpu::interface::subgroups;
        match self {
            SubgroupOps::Used => subgroups::USED,
            SubgroupOps::None => subgroups::NONE,
        }
    }
}

/// A fallback a device made the context take.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
pub enum Fallback {
    /// Depth in this D24 format instead of D32_SFLOAT.
    Depth24(#[serde(serialize_with = "format_name")] vk::Format),
    /// f16 normals where octahedral ones were asked for.
    F16Normals,
    /// The lighting and tile culling passes without subgroup operations.
    NoSubgroupOps,
    /// The frame timed by the host's clock, as one group.
    HostTiming,
    /// The lighting pass in narrower strips and tiles in workgroups of fewer rows: the device runs
    /// fewer than 256 invocations per workgroup.
    NarrowWorkgroups,
    /// Surface lighting reads materials (and lights) from uniform blocks where a frame's storage
    /// buffers would be more than the device binds per stage.
    SurfaceUniformFetch,
    /// The G-buffer in two draws where a frame's attachments are more than one draw may have.
    GBufferTwoDraws,
    /// Alpha-blended meshes blended into an RGBA16F layer: the lit image's format cannot blend.
    BlendLayer,
}

fn format_name<S: serde::Serializer>(format: &vk::Format, s: S) -> std::result::Result<S::Ok, S::Error> {
    s.serialize_str(&format!("{format:?}"))
}

impl std::fmt::Display for Fallback {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Fallback::Depth24(format) => write!(f, "depth in {format:?}: the device has no D32_SFLOAT depth attachment"),
            Fallback::F16Normals => write!(f, "f16 normals: the device cannot store RG16_SNORM (octahedral) normals"),
            Fallback::NoSubgroupOps => write!(f, "lighting without subgroup operations: the device lacks subgroup ballot"),
            Fallback::HostTiming => write!(f, "host wall-clock timing of the whole frame: the queue writes no timestamps"),
            Fallback::NarrowWorkgroups => {
                write!(f, "narrower lighting workgroups: the device runs fewer than 256 invocations per workgroup")
            }
            Fallback::SurfaceUniformFetch => write!(
                f,
                "surface lighting's materials and lights from uniform blocks where its storage buffers are more than \
                 the device binds per stage"
            ),
            Fallback::GBufferTwoDraws => {
                write!(f, "the G-buffer in two draws where its colour attachments are more than the device allows in one")
            }
            Fallback::BlendLayer => write!(f, "alpha blending through an RGBA16F layer: the lit image's format cannot blend"),
        }
    }
}

/// The context's choices, made once from its device's capabilities.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct DeviceChoices {
    pub depth_format: vk::Format,
    pub subgroups: SubgroupOps,
    pub timing: TimingSource,
    /// Every fallback taken (also those taken per frame, such as f16 normals, where they would be).
    pub fallbacks: Vec<Fallback>,
}

impl DeviceChoices {
    pub fn new(caps: &Capabilities) -> Result<Self> {
        let depth_format =
            DEPTH_FORMATS.into_iter().find(|&f| caps.has(&Need::Format(f, &[DepthAttachment]))).ok_or_else(|| {
                crate::Error::Unsupported(format!(
                    "the G-buffer needs a depth attachment format (D32_SFLOAT or D24); {} has none",
                    caps.name
                ))
            })?;
        let subgroups = if SUBGROUP_BROADCAST.iter().all(|n| caps.has(n)) { SubgroupOps::Used } else { SubgroupOps::None };
        let timing = if PASS_TIMESTAMPS.iter().all(|n| caps.has(n)) {
            TimingSource::DeviceTimestamps
        } else {
            TimingSource::HostWallClock
        };
        let mut fallbacks = Vec::new();
        if depth_format != DEPTH_FORMATS[0] {
            fallbacks.push(Fallback::Depth24(depth_format));
        }
        if gbuffer_layout(caps, GBufferLayout::default())?.normal != NormalEncoding::Oct16 {
            fallbacks.push(Fallback::F16Normals);
        }
        if subgroups == SubgroupOps::None {
            fallbacks.push(Fallback::NoSubgroupOps);
        }
        if timing == TimingSource::HostWallClock {
            fallbacks.push(Fallback::HostTiming);
        }
        for f in &fallbacks {
            log::info!("{}: {f}", caps.name);
        }
        Ok(DeviceChoices { depth_format, subgroups, timing, fallbacks })
    }
}

/// The G-buffer layout a frame asking for `requested` gets: octahedral normals become f16 normals
/// where the device cannot store RG16_SNORM; any other format the device lacks is an error.
pub fn gbuffer_layout(caps: &Capabilities, requested: GBufferLayout) -> Result<GBufferLayout> {
    let mut layout = requested;
    if layout.normal == NormalEncoding::Oct16 && !layout.needs().iter().all(|n| caps.has(n)) {
        layout.normal = NormalEncoding::F16;
    }
    caps.require(&format!("the G-buffer layout {}", layout.describe()), &layout.needs())?;
    Ok(layout)
}

// ---- The compute passes against the device's limits (Vulkan's guarantees in brackets). Per stage,
// the lighting pass binds 3 storage buffers, 4 storage images [4] (its material inputs, tint and
// glow, are sampled images read with texelFetch), 2 uniform blocks of at most 16 KiB [12, 16384
// bytes] and 128 bytes of push constants [128]; in-pass culling 4 128 bytes of shared memory
// [16384]; tile culling 2 storage buffers and 2 storage images. Two choices depend on the device:
// - workgroups: the lighting pass's strips and tiles take 256 invocations where the device has them
//   (wider workgroups cost llvmpipe less, LightLoop::workgroup), fewer rows where not [128]. Each
//   pixel's arithmetic does not depend on its workgroup, so the image is the same;
// - surface lighting reads materials and lights from storage buffers where the device binds enough
//   [4; flat with material inputs takes 6], else from uniform blocks: the same values.

/// The width of the lighting pass's narrow strips ([`STRIP_ROWS`] rows): [`NARROW_STRIP`], or the
/// widest power of two whose strip fits `invocations` (maxComputeWorkGroupInvocations; 32 at the
/// guaranteed 128).
pub fn narrow_strip(invocations: u32) -> u32 {
    let mut width = NARROW_STRIP;
    while width > 1 && width * STRIP_ROWS > invocations {
        width /= 2;
    }
    width
}

/// The rows of the lighting pass's tiled workgroups, [`TILE`] wide: the whole tile, or the most
/// rows dividing it that fit `invocations` (8 at the guaranteed 128). The shaders find a pixel's
/// tile from its position, and in-pass culling bounds the whole tile in each of its workgroups.
pub fn tile_rows(invocations: u32) -> u32 {
    let mut rows = TILE;
    while rows > 1 && TILE * rows > invocations {
        rows /= 2;
    }
    rows
}

/// Where the surface lighting pass reads materials and lights: its SURFACE_FETCH variant.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum SurfaceFetch {
    /// Storage buffers: any number of them.
    Storage,
    /// Uniform blocks of the first UNIFORM_MATERIALS materials and UNIFORM_LIGHTS lights: two
    /// storage buffers fewer, the same values (std140 and std430 agree on these structs).
    Uniform,
    /// A uniform block of the materials, the lights from a storage buffer: one fewer, any number of lights.
    UniformMaterials,
}

impl SurfaceFetch {
    /// The SURFACE_FETCH macro value of the variant.
    pub fn code(self) -> u32 {
        use crate::gpu::interface::surface_fetch;
        match self {
            SurfaceFetch::Storage => surface_fetch::STORAGE,
            SurfaceFetch::Uniform => surface_fetch::UNIFORM,
            SurfaceFetch::UniformMaterials => surface_fetch::UNIFORM_MATERIALS,
        }
    }
}

/// Storage buffers the surface lighting variant takes per stage: vertices and colours, the
/// indices (flat), the surface vertices (material inputs), and materials and lights unless `fetch`
/// reads them from uniform blocks.
pub fn surface_storage_buffers(method: ShadingMethod, inputs: bool, fetch: SurfaceFetch) -> u32 {
    let (materials, lights) = match fetch {
        SurfaceFetch::Storage => (1, 1),
        SurfaceFetch::UniformMaterials => (0, 1),
        SurfaceFetch::Uniform => (0, 0),
    };
    2 + (method == ShadingMethod::Flat) as u32 + inputs as u32 + materials + lights
}

/// The surface lighting pass's fetch: storage buffers where the device binds enough per stage
/// (maxPerStageDescriptorStorageBuffers; Vulkan guarantees 4, flat shading with material inputs
/// takes 6), else uniform blocks where the scene's `materials` (and the frame's `lights`) fit them.
pub fn surface_fetch(
    caps: &Capabilities,
    method: ShadingMethod,
    inputs: bool,
    materials: usize,
    lights: u32,
) -> Result<SurfaceFetch> {
    use crate::gpu::interface::{UNIFORM_LIGHTS, UNIFORM_MATERIALS};
    let max = caps.limits.max_per_stage_descriptor_storage_buffers;
    if surface_storage_buffers(method, inputs, SurfaceFetch::Storage) <= max {
        return Ok(SurfaceFetch::Storage);
    }
    let few_materials = materials <= UNIFORM_MATERIALS as usize;
    if few_materials && surface_storage_buffers(method, inputs, SurfaceFetch::UniformMaterials) <= max {
        return Ok(SurfaceFetch::UniformMaterials);
    }
    if few_materials && lights <= UNIFORM_LIGHTS && surface_storage_buffers(method, inputs, SurfaceFetch::Uniform) <= max {
        return Ok(SurfaceFetch::Uniform);
    }
    let needs = |fetch| surface_storage_buffers(method, inputs, fetch);
    Err(crate::Error::Unsupported(format!(
        "{method:?} shading{} of {materials} materials and {lights} lights needs {} storage buffers per shader stage \
         ({} with at most {UNIFORM_MATERIALS} materials, {} with at most {UNIFORM_LIGHTS} lights too); {} has {max} \
         (maxPerStageDescriptorStorageBuffers)",
        if inputs { " with material inputs" } else { "" },
        needs(SurfaceFetch::Storage),
        needs(SurfaceFetch::UniformMaterials),
        needs(SurfaceFetch::Uniform),
        caps.name
    )))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_subgroup_needs_are_the_flags_they_say() {
        use vk::SubgroupFeatureFlags as S;
        assert_eq!(SUBGROUP_BROADCAST, &[Need::Subgroup(vk::ShaderStageFlags::COMPUTE, S::BASIC | S::BALLOT)]);
        assert_eq!(IN_PASS_CULLING, &[Need::Subgroup(vk::ShaderStageFlags::COMPUTE, S::BASIC | S::ARITHMETIC | S::BALLOT)]);
    }

    /// Each array of descriptors in `spirv` (a variable whose type is an array) with the access
    /// chains into it whose first index is not an OpConstant: (its name, how many).
    fn dynamically_indexed_descriptor_arrays(spirv: &[u8]) -> Vec<(String, usize)> {
        use std::collections::{HashMap, HashSet};
        let words: Vec<u32> = spirv.chunks_exact(4).map(|w| u32::from_le_bytes([w[0], w[1], w[2], w[3]])).collect();
        let (mut arrays, mut pointers, mut constants) = (HashSet::new(), HashMap::new(), HashSet::new());
        let (mut variables, mut names, mut dynamic) = (HashSet::new(), HashMap::new(), HashMap::new());
        let mut at = 5; // past the header
        while at < words.len() {
            let (count, op) = ((words[at] >> 16) as usize, words[at] & 0xffff);
            let w = &words[at + 1..at + count.max(1)];
            match op {
                5 => {
                    // OpName: the id, then its name as NUL-terminated UTF-8 words.
                    let bytes: Vec<u8> = w[1..].iter().flat_map(|x| x.to_le_bytes()).take_while(|&b| b != 0).collect();
                    names.insert(w[0], String::from_utf8_lossy(&bytes).into_owned());
                }
                // OpTypeArray, OpTypeRuntimeArray: the result id.
                28 | 29 => {
                    arrays.insert(w[0]);
                }
                // OpTypePointer: result, storage class, pointee.
                32 => {
                    pointers.insert(w[0], w[2]);
                }
                // OpConstant: result type, result.
                43 => {
                    constants.insert(w[1]);
                }
                // OpVariable: result type, result, storage class; descriptors are UniformConstant,
                // Uniform or StorageBuffer ones (not shared memory, private or function arrays).
                59 if matches!(w[2], 0 | 2 | 12) && pointers.get(&w[0]).is_some_and(|t| arrays.contains(t)) => {
                    variables.insert(w[1]);
                }
                // OpAccessChain, OpInBoundsAccessChain: result type, result, base, indices.
                65 | 66 if variables.contains(&w[2]) && w.len() > 3 && !constants.contains(&w[3]) => {
                    *dynamic.entry(w[2]).or_insert(0) += 1;
                }
                _ => {}
            }
            at += count.max(1);
        }
        dynamic.into_iter().map(|(id, n)| (names.get(&id).cloned().unwrap_or(format!("%{id}")), n)).collect()
    }

    #[test]
    fn no_shader_indexes_an_array_of_descriptors_dynamically_so_no_array_dynamic_indexing_feature_is_needed() {
        // Vulkan 1.0 features shader{UniformBuffer,SampledImage,StorageBuffer,StorageImage}ArrayDynamicIndexing:
        // without them such arrays "must be indexed only by constant integral expressions"; the
        // engine requests none of them (lavapipe lacks the sampled and storage image ones).
        let f = Feature::SampledImageArrayDynamicIndexing;
        assert!(!FEATURES.contains(&f), "{f:?} is requested: then the passes using it must require it");
        let mut checked = 0;
        for v in crate::gpu::reflection::VARIANTS {
            let found = dynamically_indexed_descriptor_arrays(v.spirv);
            assert!(found.is_empty(), "{} indexes descriptor arrays with non-constant indices: {found:?}", v.name);
            checked += v.bindings.iter().filter(|b| b.count > 1).count();
        }
        assert!(checked > 0, "some variant has a descriptor array (the texture array)");
    }

    #[test]
    fn the_descriptor_array_scan_finds_a_dynamic_index() {
        // An array %3 (of %2, left undeclared: the scan reads only the array), a UniformConstant
        // variable %9 "textures" of it, a constant %6, and two access chains into %9: one with %6,
        // one with %7 (any other value).
        let name = u32::from_le_bytes(*b"text");
        let name2 = u32::from_le_bytes(*b"ures");
        #[rustfmt::skip]
        let module: Vec<u32> = vec![
            0x0723_0203, 0x0001_0000, 0, 20, 0, // header
            (5 << 16) | 5, 9, name, name2, 0,   // OpName %9 "textures"
            (4 << 16) | 28, 3, 2, 4,            // OpTypeArray %3 %2 %4
            (4 << 16) | 32, 5, 0, 3,            // OpTypePointer %5 UniformConstant %3
            (4 << 16) | 43, 1, 6, 0,            // OpConstant %1 %6 0
            (4 << 16) | 59, 5, 9, 0,            // OpVariable %5 %9 UniformConstant
            (5 << 16) | 65, 8, 10, 9, 6,        // OpAccessChain %8 %10 %9 %6
            (5 << 16) | 65, 8, 11, 9, 7,        // OpAccessChain %8 %11 %9 %7
        ];
        let bytes: Vec<u8> = module.iter().flat_map(|w| w.to_le_bytes()).collect();
        assert_eq!(dynamically_indexed_descriptor_arrays(&bytes), [("textures".to_string(), 1)]);
    }

    #[test]
    fn every_feature_a_pass_needs_is_requested() {
        use crate::gbuffer_layout::PositionEncoding;
        use crate::options::Named;
        let mut needs: Vec<Need> = FLAT_SHADING.to_vec();
        for &position in PositionEncoding::ALL {
            for &normal in NormalEncoding::ALL {
                needs.extend(GBufferLayout { position, normal }.needs());
            }
        }
        for need in needs {
            if let Need::Feature(f) = need {
                assert!(FEATURES.contains(&f), "{f:?} is needed but not requested at device creation");
            }
        }
    }
}
