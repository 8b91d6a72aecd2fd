//! Shader modules, pipeline layouts and pipelines. Pipelines are created once per Context and reused
//! for every scene and frame; specialisation constants select variants without new SPIR-V.

use super::device::Device;
use crate::error::{Error, Result};
use ash::vk;
use std::sync::Arc;

pub struct ShaderModule {
    device: Arc<Device>,
    pub raw: vk::ShaderModule,
}

impl ShaderModule {
    pub fn new(device: &Arc<Device>, spirv: &[u8], name: &str) -> Result<Self> {
        let words = ash::util::read_spv(&mut std::io::Cursor::new(spirv))
            .map_err(|e| Error::Vulkan(format!("embedded SPIR-V {name} is malformed: {e}")))?;
        let info = vk::ShaderModuleCreateInfo::default().code(&words);
        // SAFETY: `words` is SPIR-V produced by shaderc at build time.
        let raw = unsafe { device.raw.create_shader_module(&info, None) }?;
        device.name(raw, name);
        Ok(ShaderModule { device: device.clone(), raw })
    }
}

impl Drop for ShaderModule {
    fn drop(&mut self) {
        // SAFETY: pipelines made from the module do not need it after creation.
        unsafe { self.device.raw.destroy_shader_module(self.raw, None) };
    }
}

/// A pipeline with its own layout (one descriptor set layout + push-constant range).
pub struct Pipeline {
    device: Arc<Device>,
    pub raw: vk::Pipeline,
    pub layout: vk::PipelineLayout,
    pub set_layout: vk::DescriptorSetLayout,
}

/// Creates the descriptor-set layout and pipeline layout shared by `compute` and `graphics` below.
fn layouts(
    device: &Arc<Device>,
    bindings: &[vk::DescriptorSetLayoutBinding],
    push: vk::PushConstantRange,
    name: &str,
) -> Result<(vk::DescriptorSetLayout, vk::PipelineLayout)> {
    let set_info = vk::DescriptorSetLayoutCreateInfo::default().bindings(bindings);
    // SAFETY: valid create-infos; both layouts are destroyed with the Pipeline.
    unsafe {
        let set_layout = device.raw.create_descriptor_set_layout(&set_info, None)?;
        device.name(set_layout, &format!("{name} set layout"));
        let set_layouts = [set_layout];
        let ranges = [push];
        let info = vk::PipelineLayoutCreateInfo::default().set_layouts(&set_layouts).push_constant_ranges(&ranges);
        let layout = device.raw.create_pipeline_layout(&info, None)?;
        device.name(layout, &format!("{name} layout"));
        Ok((set_layout, layout))
    }
}

/// Specialisation constants as (constant_id, u32 value) pairs.
fn specialization(values: &[(u32, u32)]) -> (Vec<vk::SpecializationMapEntry>, Vec<u8>) {
    let entries = values
        .iter()
        .enumerate()
        .map(|(i, &(id, _))| vk::SpecializationMapEntry { constant_id: id, offset: 4 * i as u32, size: 4 })
        .collect();
    let data = values.iter().flat_map(|&(_, v)| v.to_ne_bytes()).collect();
    (entries, data)
}

impl Pipeline {
    pub fn compute(
        device: &Arc<Device>,
        module: &ShaderModule,
        bindings: &[vk::DescriptorSetLayoutBinding],
        push: vk::PushConstantRange,
        spec: &[(u32, u32)],
        name: &str,
    ) -> Result<Self> {
        let (set_layout, layout) = layouts(device, bindings, push, name)?;
        let (entries, data) = specialization(spec);
        let spec_info = vk::SpecializationInfo::default().map_entries(&entries).data(&data);
        let stage = vk::PipelineShaderStageCreateInfo::default()
            .stage(vk::ShaderStageFlags::COMPUTE)
            .module(module.raw)
            .name(c"main")
            .specialization_info(&spec_info);
        let info = [vk::ComputePipelineCreateInfo::default().stage(stage).layout(layout)];
        // SAFETY: module and layout are live; the create-info points at locals.
        let raw = unsafe { device.raw.create_compute_pipelines(vk::PipelineCache::null(), &info, None) }
            .map_err(|(_, e)| Error::Vulkan(format!("creating compute pipeline {name}: {e:?}")))?[0];
        device.name(raw, name);
        Ok(Pipeline { device: device.clone(), raw, layout, set_layout })
    }

    /// A graphics pipeline for dynamic rendering (no VkRenderPass): triangle lists, no culling in
    /// fixed function (the fragment shader culls single-sided back faces, per material), reversed-Z
    /// depth test GREATER, viewport and scissor dynamic.
    #[allow(clippy::too_many_arguments)]
    pub fn graphics(
        device: &Arc<Device>,
        vertex: &ShaderModule,
        fragment: &ShaderModule,
        vertex_input: &vk::PipelineVertexInputStateCreateInfo,
        color_formats: &[vk::Format],
        depth_format: vk::Format,
        bindings: &[vk::DescriptorSetLayoutBinding],
        push: vk::PushConstantRange,
        spec: &[(u32, u32)],
        name: &str,
    ) -> Result<Self> {
        let (set_layout, layout) = layouts(device, bindings, push, name)?;
        let (entries, data) = specialization(spec);
        let spec_info = vk::SpecializationInfo::default().map_entries(&entries).data(&data);
        let stages = [
            vk::PipelineShaderStageCreateInfo::default()
                .stage(vk::ShaderStageFlags::VERTEX)
                .module(vertex.raw)
                .name(c"main")
                .specialization_info(&spec_info),
            vk::PipelineShaderStageCreateInfo::default()
                .stage(vk::ShaderStageFlags::FRAGMENT)
                .module(fragment.raw)
                .name(c"main")
                .specialization_info(&spec_info),
        ];
        let assembly = vk::PipelineInputAssemblyStateCreateInfo::default().topology(vk::PrimitiveTopology::TRIANGLE_LIST);
        let viewport = vk::PipelineViewportStateCreateInfo::default().viewport_count(1).scissor_count(1);
        let raster = vk::PipelineRasterizationStateCreateInfo::default()
            .polygon_mode(vk::PolygonMode::FILL)
            .cull_mode(vk::CullModeFlags::NONE)
            .front_face(vk::FrontFace::COUNTER_CLOCKWISE)
            .line_width(1.0);
        let multisample = vk::PipelineMultisampleStateCreateInfo::default().rasterization_samples(vk::SampleCountFlags::TYPE_1);
        let depth = vk::PipelineDepthStencilStateCreateInfo::default()
            .depth_test_enable(true)
            .depth_write_enable(true)
            .depth_compare_op(vk::CompareOp::GREATER);
        let blend_attachments: Vec<_> = color_formats
            .iter()
            .map(|_| vk::PipelineColorBlendAttachmentState::default().color_write_mask(vk::ColorComponentFlags::RGBA))
            .collect();
        let blend = vk::PipelineColorBlendStateCreateInfo::default().attachments(&blend_attachments);
        let dynamic_states = [vk::DynamicState::VIEWPORT, vk::DynamicState::SCISSOR];
        let dynamic = vk::PipelineDynamicStateCreateInfo::default().dynamic_states(&dynamic_states);
        // Dynamic rendering: the attachment formats are declared here instead of in a VkRenderPass.
        let mut rendering = vk::PipelineRenderingCreateInfo::default()
            .color_attachment_formats(color_formats)
            .depth_attachment_format(depth_format);
        let info = [vk::GraphicsPipelineCreateInfo::default()
            .stages(&stages)
            .vertex_input_state(vertex_input)
            .input_assembly_state(&assembly)
            .viewport_state(&viewport)
            .rasterization_state(&raster)
            .multisample_state(&multisample)
            .depth_stencil_state(&depth)
            .color_blend_state(&blend)
            .dynamic_state(&dynamic)
            .layout(layout)
            .push_next(&mut rendering)];
        // SAFETY: all referenced objects are live and the create-info points at locals.
        let raw = unsafe { device.raw.create_graphics_pipelines(vk::PipelineCache::null(), &info, None) }
            .map_err(|(_, e)| Error::Vulkan(format!("creating graphics pipeline {name}: {e:?}")))?[0];
        device.name(raw, name);
        Ok(Pipeline { device: device.clone(), raw, layout, set_layout })
    }
}

impl Drop for Pipeline {
    fn drop(&mut self) {
        // SAFETY: no command buffer using the pipeline is pending (every submit waits on its fence).
        unsafe {
            self.device.raw.destroy_pipeline(self.raw, None);
            self.device.raw.destroy_pipeline_layout(self.layout, None);
            self.device.raw.destroy_descriptor_set_layout(self.set_layout, None);
        }
    }
}

/// Shorthand for a descriptor-set layout binding of one descriptor.
pub fn binding(index: u32, kind: vk::DescriptorType, stages: vk::ShaderStageFlags) -> vk::DescriptorSetLayoutBinding<'static> {
    vk::DescriptorSetLayoutBinding::default().binding(index).descriptor_type(kind).descriptor_count(1).stage_flags(stages)
}
