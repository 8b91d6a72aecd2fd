//! The valid-usage rules the wrappers can check at the call, against the **effective** limits: the
//! device's, or a device profile's where one narrows them (src/vulkan/profile.rs). A violation is
//! an error naming the limit and the VUID, in every build: a driver with generous limits (lavapipe)
//! would accept the call, and one at the spec's minimums would not, so the call is refused
//! everywhere, before the driver sees it.
//!
//! Checked here: descriptor counts per stage and per set and the push-constant range at pipeline
//! layout creation, resources per stage at pipeline creation, colour attachments and vertex input
//! at graphics pipeline creation, image extents at image creation, and dispatch grids. Buffer
//! ranges and offset alignments are checked where a descriptor is written
//! (src/vulkan/descriptors.rs), and descriptor pool sizes by the pool itself.

use super::capabilities::Capabilities;
use crate::error::{Error, Result};
use ash::vk;

/// The stages illume's pipelines use, as the spec names them in messages.
const STAGES: [(vk::ShaderStageFlags, &str); 3] = [
    (vk::ShaderStageFlags::VERTEX, "vertex"),
    (vk::ShaderStageFlags::FRAGMENT, "fragment"),
    (vk::ShaderStageFlags::COMPUTE, "compute"),
];

/// A binding of a set layout, as the checks see it: its descriptor type, count and stages.
#[derive(Clone, Copy, Debug)]
pub struct LayoutBinding {
    /// Its descriptor type.
    pub ty: vk::DescriptorType,
    /// Its number of descriptors (an array's length).
    pub count: u32,
    /// The stages that may access it.
    pub stages: vk::ShaderStageFlags,
}

/// One per-stage or per-set limit on descriptors: which descriptor types count against it, the
/// limit's name and value, and the VUID.
struct DescriptorLimit {
    types: &'static [vk::DescriptorType],
    name: &'static str,
    value: fn(&vk::PhysicalDeviceLimits) -> u32,
    vuid: &'static str,
}

use vk::DescriptorType as T;

const PER_STAGE: [DescriptorLimit; 5] = [
    DescriptorLimit {
        types: &[T::SAMPLER, T::COMBINED_IMAGE_SAMPLER],
        name: "maxPerStageDescriptorSamplers",
        value: |l| l.max_per_stage_descriptor_samplers,
        vuid: "VUID-VkPipelineLayoutCreateInfo-descriptorType-03016",
    },
    DescriptorLimit {
        types: &[T::UNIFORM_BUFFER, T::UNIFORM_BUFFER_DYNAMIC],
        name: "maxPerStageDescriptorUniformBuffers",
        value: |l| l.max_per_stage_descriptor_uniform_buffers,
        vuid: "VUID-VkPipelineLayoutCreateInfo-descriptorType-03017",
    },
    DescriptorLimit {
        types: &[T::STORAGE_BUFFER, T::STORAGE_BUFFER_DYNAMIC],
        name: "maxPerStageDescriptorStorageBuffers",
        value: |l| l.max_per_stage_descriptor_storage_buffers,
        vuid: "VUID-VkPipelineLayoutCreateInfo-descriptorType-03018",
    },
    DescriptorLimit {
        types: &[T::COMBINED_IMAGE_SAMPLER, T::SAMPLED_IMAGE, T::UNIFORM_TEXEL_BUFFER],
        name: "maxPerStageDescriptorSampledImages",
        value: |l| l.max_per_stage_descriptor_sampled_images,
        vuid: "VUID-VkPipelineLayoutCreateInfo-descriptorType-06939",
    },
    DescriptorLimit {
        types: &[T::STORAGE_IMAGE, T::STORAGE_TEXEL_BUFFER],
        name: "maxPerStageDescriptorStorageImages",
        value: |l| l.max_per_stage_descriptor_storage_images,
        vuid: "VUID-VkPipelineLayoutCreateInfo-descriptorType-03020",
    },
];

const PER_SET: [DescriptorLimit; 5] = [
    DescriptorLimit {
        types: &[T::SAMPLER, T::COMBINED_IMAGE_SAMPLER],
        name: "maxDescriptorSetSamplers",
        value: |l| l.max_descriptor_set_samplers,
        vuid: "VUID-VkPipelineLayoutCreateInfo-descriptorType-03028",
    },
    DescriptorLimit {
        types: &[T::UNIFORM_BUFFER],
        name: "maxDescriptorSetUniformBuffers",
        value: |l| l.max_descriptor_set_uniform_buffers,
        vuid: "VUID-VkPipelineLayoutCreateInfo-descriptorType-03029",
    },
    DescriptorLimit {
        types: &[T::STORAGE_BUFFER],
        name: "maxDescriptorSetStorageBuffers",
        value: |l| l.max_descriptor_set_storage_buffers,
        vuid: "VUID-VkPipelineLayoutCreateInfo-descriptorType-03031",
    },
    DescriptorLimit {
        types: &[T::COMBINED_IMAGE_SAMPLER, T::SAMPLED_IMAGE, T::UNIFORM_TEXEL_BUFFER],
        name: "maxDescriptorSetSampledImages",
        value: |l| l.max_descriptor_set_sampled_images,
        vuid: "VUID-VkPipelineLayoutCreateInfo-descriptorType-03033",
    },
    DescriptorLimit {
        types: &[T::STORAGE_IMAGE, T::STORAGE_TEXEL_BUFFER],
        name: "maxDescriptorSetStorageImages",
        value: |l| l.max_descriptor_set_storage_images,
        vuid: "VUID-VkPipelineLayoutCreateInfo-descriptorType-03034",
    },
];

fn exceeded(caps: &Capabilities, what: &str, needs: String, allows: u64, limit: &str, vuid: &str) -> Error {
    Error::Unsupported(format!("{what} needs {needs}; {} allows {allows} ({limit}, {vuid})", caps.name))
}

/// A pipeline layout of one set with `bindings` and a push-constant block of `push_bytes` (0: none),
/// for a pipeline whose shaders are `stages`. Also the per-stage resource count the pipeline's
/// creation is checked against (maxPerStageResources), where `color_attachments` count for the
/// fragment stage.
pub fn pipeline_layout(
    caps: &Capabilities,
    what: &str,
    bindings: &[LayoutBinding],
    push_bytes: u32,
    stages: vk::ShaderStageFlags,
    color_attachments: u32,
) -> Result<()> {
    let l = &caps.limits;
    // One set layout: setLayoutCount 1 (VUID-VkPipelineLayoutCreateInfo-setLayoutCount-00286).
    if l.max_bound_descriptor_sets < 1 {
        return Err(exceeded(
            caps,
            what,
            "1 descriptor set".into(),
            l.max_bound_descriptor_sets as u64,
            "maxBoundDescriptorSets",
            "VUID-VkPipelineLayoutCreateInfo-setLayoutCount-00286",
        ));
    }
    if push_bytes > l.max_push_constants_size {
        return Err(exceeded(
            caps,
            what,
            format!("a {push_bytes}-byte push-constant block"),
            l.max_push_constants_size as u64,
            "maxPushConstantsSize",
            "VUID-VkPushConstantRange-size-00298",
        ));
    }
    let count = |types: &[vk::DescriptorType], stage: Option<vk::ShaderStageFlags>| -> u64 {
        bindings
            .iter()
            .filter(|b| types.contains(&b.ty) && stage.is_none_or(|s| b.stages.intersects(s)))
            .map(|b| b.count as u64)
            .sum()
    };
    for (stage, stage_name) in STAGES {
        for limit in &PER_STAGE {
            let (n, max) = (count(limit.types, Some(stage)), (limit.value)(l) as u64);
            if n > max {
                let needs = format!("{n} {} descriptors in the {stage_name} stage", kind_words(limit.types[0]));
                return Err(exceeded(caps, what, needs, max, limit.name, limit.vuid));
            }
        }
        if stages.contains(stage) {
            // Every descriptor the stage can access, and for fragment shaders the colour attachments.
            let all: u64 = bindings.iter().filter(|b| b.stages.intersects(stage)).map(|b| b.count as u64).sum();
            let n = all + if stage == vk::ShaderStageFlags::FRAGMENT { color_attachments as u64 } else { 0 };
            let vuid = if stage == vk::ShaderStageFlags::COMPUTE {
                "VUID-VkComputePipelineCreateInfo-layout-01687"
            } else {
                "VUID-VkGraphicsPipelineCreateInfo-layout-01688"
            };
            if n > l.max_per_stage_resources as u64 {
                let needs = format!("{n} resources in the {stage_name} stage");
                return Err(exceeded(caps, what, needs, l.max_per_stage_resources as u64, "maxPerStageResources", vuid));
            }
            if stage == vk::ShaderStageFlags::FRAGMENT {
                // The spec counts the storage resources a fragment shader writes with its colour
                // attachments; the validation layer every storage resource it accesses
                // (VUID-RuntimeSpirv-Location-06428). Counted as the layer does: the stricter.
                let storage = count(&[T::STORAGE_BUFFER, T::STORAGE_BUFFER_DYNAMIC, T::STORAGE_IMAGE], Some(stage));
                let n = storage + color_attachments as u64;
                let max = l.max_fragment_combined_output_resources as u64;
                if n > max {
                    let needs = format!("{n} colour attachments, storage buffers and storage images in the fragment stage");
                    return Err(exceeded(
                        caps,
                        what,
                        needs,
                        max,
                        "maxFragmentCombinedOutputResources",
                        "VUID-RuntimeSpirv-Location-06428",
                    ));
                }
            }
        }
    }
    for limit in &PER_SET {
        let (n, max) = (count(limit.types, None), (limit.value)(l) as u64);
        if n > max {
            let needs = format!("{n} {} descriptors in one set", kind_words(limit.types[0]));
            return Err(exceeded(caps, what, needs, max, limit.name, limit.vuid));
        }
    }
    Ok(())
}

fn kind_words(ty: vk::DescriptorType) -> &'static str {
    match ty {
        T::SAMPLER => "sampler",
        T::UNIFORM_BUFFER => "uniform buffer",
        T::STORAGE_BUFFER => "storage buffer",
        T::COMBINED_IMAGE_SAMPLER => "sampled image",
        T::STORAGE_IMAGE => "storage image",
        _ => "other",
    }
}

/// A graphics pipeline's colour attachments (dynamic rendering) and fragment outputs.
pub fn color_attachments(caps: &Capabilities, what: &str, count: u32) -> Result<()> {
    let l = &caps.limits;
    if count > l.max_color_attachments {
        return Err(exceeded(
            caps,
            what,
            format!("{count} colour attachments"),
            l.max_color_attachments as u64,
            "maxColorAttachments",
            "VUID-VkPipelineRenderingCreateInfo-colorAttachmentCount-09533",
        ));
    }
    // The fragment shader writes one output per attachment, at locations 0..count.
    if count > l.max_fragment_output_attachments {
        return Err(exceeded(
            caps,
            what,
            format!("{count} fragment shader outputs"),
            l.max_fragment_output_attachments as u64,
            "maxFragmentOutputAttachments",
            "VUID-RuntimeSpirv-Location-06272",
        ));
    }
    Ok(())
}

/// A graphics pipeline's attachment formats: each colour format a colour attachment, one it
/// blends into blendable, the depth format a depth attachment.
pub fn attachment_formats(
    caps: &Capabilities,
    what: &str,
    color_formats: &[vk::Format],
    depth_format: vk::Format,
    blends: bool,
) -> Result<()> {
    use vk::FormatFeatureFlags2 as F;
    let lacks = |needs: String, vuid: &str, words: &str| {
        Err(Error::Unsupported(format!("{what} needs {needs} ({vuid}); {} {words}", caps.name)))
    };
    for &format in color_formats {
        let features = caps.format_features(format);
        if !features.contains(F::COLOR_ATTACHMENT) {
            return lacks(
                format!("{format:?} as a colour attachment"),
                "VUID-VkGraphicsPipelineCreateInfo-renderPass-06582",
                "lacks it",
            );
        }
        if blends && !features.contains(F::COLOR_ATTACHMENT_BLEND) {
            return lacks(
                format!("to blend into {format:?}"),
                "VUID-VkGraphicsPipelineCreateInfo-renderPass-06062",
                "cannot blend it",
            );
        }
    }
    if !caps.format_features(depth_format).contains(F::DEPTH_STENCIL_ATTACHMENT) {
        return lacks(
            format!("{depth_format:?} as a depth attachment"),
            "VUID-VkGraphicsPipelineCreateInfo-renderPass-06587",
            "lacks it",
        );
    }
    Ok(())
}

/// A graphics pipeline's vertex input: its attributes (locations, offsets) and bindings (numbers,
/// strides).
pub fn vertex_input(
    caps: &Capabilities,
    what: &str,
    attributes: &[vk::VertexInputAttributeDescription],
    bindings: &[vk::VertexInputBindingDescription],
) -> Result<()> {
    let l = &caps.limits;
    let checks = [
        (
            attributes.len() as u64,
            l.max_vertex_input_attributes,
            "vertex attributes",
            "maxVertexInputAttributes",
            "VUID-VkPipelineVertexInputStateCreateInfo-vertexAttributeDescriptionCount-00614",
        ),
        (
            bindings.len() as u64,
            l.max_vertex_input_bindings,
            "vertex buffer bindings",
            "maxVertexInputBindings",
            "VUID-VkPipelineVertexInputStateCreateInfo-vertexBindingDescriptionCount-00613",
        ),
        (
            attributes.iter().map(|a| a.location as u64 + 1).max().unwrap_or(0),
            l.max_vertex_input_attributes,
            "vertex attribute locations up to",
            "maxVertexInputAttributes",
            "VUID-VkVertexInputAttributeDescription-location-00620",
        ),
        (
            bindings.iter().map(|b| b.binding as u64 + 1).max().unwrap_or(0),
            l.max_vertex_input_bindings,
            "vertex buffer bindings up to",
            "maxVertexInputBindings",
            "VUID-VkVertexInputBindingDescription-binding-00618",
        ),
        (
            attributes.iter().map(|a| a.offset as u64).max().unwrap_or(0),
            l.max_vertex_input_attribute_offset,
            "a vertex attribute at offset",
            "maxVertexInputAttributeOffset",
            "VUID-VkVertexInputAttributeDescription-offset-00622",
        ),
        (
            bindings.iter().map(|b| b.stride as u64).max().unwrap_or(0),
            l.max_vertex_input_binding_stride,
            "a vertex stride of",
            "maxVertexInputBindingStride",
            "VUID-VkVertexInputBindingDescription-stride-00619",
        ),
    ];
    for (n, max, words, limit, vuid) in checks {
        if n > max as u64 {
            return Err(exceeded(caps, what, format!("{words} {n}"), max as u64, limit, vuid));
        }
    }
    Ok(())
}

/// A 2D image's extent: maxImageDimension2D, and for a colour or depth attachment the framebuffer
/// limits too (dynamic rendering's render area lies within its attachments). The viewport, set to
/// an attachment's extent, needs no check of its own: the spec requires maxViewportDimensions to
/// hold the largest attachment.
pub fn image_extent(caps: &Capabilities, what: &str, extent: vk::Extent2D, usage: vk::ImageUsageFlags) -> Result<()> {
    let l = &caps.limits;
    let side = extent.width.max(extent.height);
    if side > l.max_image_dimension2_d {
        let vuid = if extent.width > l.max_image_dimension2_d {
            "VUID-VkImageCreateInfo-extent-02252"
        } else {
            "VUID-VkImageCreateInfo-extent-02253"
        };
        return Err(exceeded(
            caps,
            what,
            format!("a {} × {} image", extent.width, extent.height),
            l.max_image_dimension2_d as u64,
            "maxImageDimension2D",
            vuid,
        ));
    }
    let attachment = vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT;
    if usage.intersects(attachment) {
        if extent.width > l.max_framebuffer_width {
            return Err(exceeded(
                caps,
                what,
                format!("an attachment {} pixels wide", extent.width),
                l.max_framebuffer_width as u64,
                "maxFramebufferWidth",
                "VUID-VkImageCreateInfo-usage-00964",
            ));
        }
        if extent.height > l.max_framebuffer_height {
            return Err(exceeded(
                caps,
                what,
                format!("an attachment {} pixels high", extent.height),
                l.max_framebuffer_height as u64,
                "maxFramebufferHeight",
                "VUID-VkImageCreateInfo-usage-00965",
            ));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn caps() -> Capabilities {
        let mut limits = vk::PhysicalDeviceLimits::default();
        super::super::profile::set_required_limits(&mut limits);
        Capabilities::for_tests("minimum device", limits)
    }

    fn binding(ty: vk::DescriptorType, count: u32, stages: vk::ShaderStageFlags) -> LayoutBinding {
        LayoutBinding { ty, count, stages }
    }

    #[test]
    fn five_storage_buffers_in_one_stage_exceed_the_minimum_and_the_message_names_the_vuid() {
        let c = vk::ShaderStageFlags::COMPUTE;
        let four = vec![binding(T::STORAGE_BUFFER, 1, c); 4];
        assert!(pipeline_layout(&caps(), "p", &four, 0, c, 0).is_ok());
        let mut five = four.clone();
        five.push(binding(T::STORAGE_BUFFER, 1, c));
        let e = pipeline_layout(&caps(), "surface lighting", &five, 0, c, 0).unwrap_err().to_string();
        assert!(e.contains("surface lighting needs 5 storage buffer descriptors in the compute stage"), "{e}");
        assert!(e.contains("maxPerStageDescriptorStorageBuffers, VUID-VkPipelineLayoutCreateInfo-descriptorType-03018"), "{e}");
        // Split across stages, the same five are within the per-stage limit (and the per-set one).
        let mut split = four;
        split.push(binding(T::STORAGE_BUFFER, 1, vk::ShaderStageFlags::VERTEX));
        assert!(pipeline_layout(&caps(), "p", &split, 0, c | vk::ShaderStageFlags::VERTEX, 0).is_ok());
    }

    #[test]
    fn texture_arrays_count_as_samplers_and_sampled_images_and_attachments_as_fragment_resources() {
        let f = vk::ShaderStageFlags::FRAGMENT;
        let seventeen = [binding(T::COMBINED_IMAGE_SAMPLER, 17, f)];
        let e = pipeline_layout(&caps(), "g", &seventeen, 0, f, 0).unwrap_err().to_string();
        assert!(e.contains("maxPerStageDescriptorSamplers"), "{e}");
        let e = color_attachments(&caps(), "gbuffer", 6).unwrap_err().to_string();
        assert!(e.contains("6 colour attachments") && e.contains("allows 4 (maxColorAttachments"), "{e}");
        assert!(color_attachments(&caps(), "gbuffer", 4).is_ok());
        let e = pipeline_layout(&caps(), "g", &[], 132, f, 0).unwrap_err().to_string();
        assert!(e.contains("VUID-VkPushConstantRange-size-00298"), "{e}");
    }

    #[test]
    fn extents_are_checked_against_the_image_and_framebuffer_limits() {
        let e = image_extent(&caps(), "lit image", vk::Extent2D { width: 4097, height: 16 }, vk::ImageUsageFlags::STORAGE)
            .unwrap_err()
            .to_string();
        assert!(e.contains("VUID-VkImageCreateInfo-extent-02252"), "{e}");
        let ok = vk::Extent2D { width: 4096, height: 4096 };
        assert!(image_extent(&caps(), "x", ok, vk::ImageUsageFlags::COLOR_ATTACHMENT).is_ok());
    }
}
