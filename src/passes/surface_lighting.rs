//! Surface lighting pass (glsl/surface_lighting.comp): the lighting equation per vertex (Gouraud) or
//! per triangle (flat), before rasterisation. Writes two colours per element (front, back side).

use crate::error::Result;
use crate::gpu_types::SurfaceParams;
use crate::gpu_types::{spec_constants, SceneFeatures};
use crate::options::{ShadingMethod, SpecularModel};
use crate::shaders::spirv;
use crate::vulkan::pipeline::{binding, Pipeline, ShaderModule};
use crate::vulkan::Device;
use ash::vk;
use std::sync::Arc;

pub const WORKGROUP: u32 = 64;

pub fn create_pipeline(
    device: &Arc<Device>,
    method: ShadingMethod,
    specular: SpecularModel,
    features: SceneFeatures,
) -> Result<Pipeline> {
    let name = format!("surface_lighting.comp.{}", crate::passes::method_variant(method));
    let module = ShaderModule::new(device, spirv(&name)?, &name)?;
    let c = vk::ShaderStageFlags::COMPUTE;
    let sb = vk::DescriptorType::STORAGE_BUFFER;
    // vertices, indices, materials, lights, colours (as in the shader).
    let set: Vec<_> = (0..5).map(|i| binding(i, sb, c)).collect();
    let push = vk::PushConstantRange { stage_flags: c, offset: 0, size: std::mem::size_of::<SurfaceParams>() as u32 };
    Pipeline::compute(
        device,
        &module,
        &set,
        push,
        &spec_constants(specular, features),
        &format!("surface lighting {method:?} {specular:?}"),
    )
}

pub fn record(device: &Device, cmd: vk::CommandBuffer, pipeline: &Pipeline, set: vk::DescriptorSet, params: &SurfaceParams) {
    // SAFETY: `cmd` is recording outside a render pass; handles live until the fence signals.
    unsafe {
        device.raw.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::COMPUTE, pipeline.raw);
        device.raw.cmd_bind_descriptor_sets(cmd, vk::PipelineBindPoint::COMPUTE, pipeline.layout, 0, &[set], &[]);
        device.raw.cmd_push_constants(cmd, pipeline.layout, vk::ShaderStageFlags::COMPUTE, 0, bytemuck::bytes_of(params));
        device.raw.cmd_dispatch(cmd, params.counts[0].div_ceil(WORKGROUP).max(1), 1, 1);
    }
}
