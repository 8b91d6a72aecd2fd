//! Lighting pass (glsl/lighting.comp): one compute invocation per pixel, one 16×16 workgroup per
//! tile; culls the light list per tile (optional), reads the G-buffer, writes the linear HDR image.

use crate::error::Result;
use crate::gbuffer_layout::GBufferLayout;
use crate::gpu_types::{LightingParams, SceneFeatures};
use crate::options::SpecularModel;
use crate::shaders::spirv;
use crate::vulkan::pipeline::{binding, Pipeline, ShaderModule};
use crate::vulkan::Device;
use ash::vk;
use std::sync::Arc;

/// The tile size of lighting.comp (TILE): one workgroup per 16×16 tile.
pub const WORKGROUP: u32 = 16;

pub fn create_pipeline(device: &Arc<Device>, layout: GBufferLayout, specular: SpecularModel, features: SceneFeatures, culling: bool) -> Result<Pipeline> {
    let name = format!("lighting.comp.{}", layout.shader_suffix());
    let module = ShaderModule::new(device, spirv(&name)?, &name)?;
    use vk::DescriptorType as D;
    let c = vk::ShaderStageFlags::COMPUTE;
    // Bindings as declared in lighting.comp: position, normal, material word, output, lights, materials.
    let set = [binding(0, D::STORAGE_IMAGE, c), binding(1, D::STORAGE_IMAGE, c), binding(2, D::STORAGE_IMAGE, c), binding(3, D::STORAGE_IMAGE, c), binding(4, D::STORAGE_BUFFER, c), binding(5, D::STORAGE_BUFFER, c)];
    let push = vk::PushConstantRange { stage_flags: c, offset: 0, size: std::mem::size_of::<LightingParams>() as u32 };
    let f = features.spec_constants();
    let spec = [(0, specular.spec_constant()), f[0], f[1], f[2], (4, culling as u32)];
    Pipeline::compute(device, &module, &set, push, &spec, &format!("lighting pipeline {} {specular:?} {features:?} culling {culling}", layout.shader_suffix()))
}

pub fn record(device: &Device, cmd: vk::CommandBuffer, pipeline: &Pipeline, set: vk::DescriptorSet, params: &LightingParams) {
    let groups = |n: u32| n.div_ceil(WORKGROUP);
    // SAFETY: `cmd` is recording outside a render pass; handles live until the fence signals.
    unsafe {
        device.raw.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::COMPUTE, pipeline.raw);
        device.raw.cmd_bind_descriptor_sets(cmd, vk::PipelineBindPoint::COMPUTE, pipeline.layout, 0, &[set], &[]);
        device.raw.cmd_push_constants(cmd, pipeline.layout, vk::ShaderStageFlags::COMPUTE, 0, bytemuck::bytes_of(params));
        device.raw.cmd_dispatch(cmd, groups(params.size[0]), groups(params.size[1]), 1);
    }
}
