//! Colour raster pass (glsl/raster_color.vert/.frag): draws the scene straight into the lit image —
//! flat (per-triangle colours), Gouraud (interpolated vertex colours) or forward (per-fragment
//! lighting). Same vertex input and depth convention as the G-buffer pass.

use super::gbuffer::vertex_input;
use crate::error::Result;
use crate::gbuffer_layout::DEPTH_FORMAT;
use crate::gpu_types::RasterParams;
use crate::gpu_types::{spec_constants, SceneFeatures};
use crate::options::{ShadingMethod, SpecularModel};
use crate::renderer::{FrameTargets, GpuScene};
use crate::scene::MeshRange;
use crate::shaders::spirv;
use crate::vulkan::pipeline::{binding, Pipeline, ShaderModule};
use crate::vulkan::Device;
use ash::vk;
use std::sync::Arc;

pub fn create_pipeline(
    device: &Arc<Device>,
    method: ShadingMethod,
    specular: SpecularModel,
    features: SceneFeatures,
) -> Result<Pipeline> {
    let variant = crate::passes::method_variant(method);
    let vs = ShaderModule::new(device, spirv(&format!("raster_color.vert.{variant}"))?, "raster_color.vert")?;
    let fs = ShaderModule::new(device, spirv(&format!("raster_color.frag.{variant}"))?, "raster_color.frag")?;
    let (bindings, attributes) = vertex_input(method == ShadingMethod::Forward);
    let input = vk::PipelineVertexInputStateCreateInfo::default()
        .vertex_binding_descriptions(&bindings)
        .vertex_attribute_descriptions(&attributes);
    let both = vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT;
    let sb = vk::DescriptorType::STORAGE_BUFFER;
    // colours, materials, lights (as in the shaders).
    let set = [binding(0, sb, both), binding(1, sb, both), binding(2, sb, both)];
    let push = vk::PushConstantRange { stage_flags: both, offset: 0, size: std::mem::size_of::<RasterParams>() as u32 };
    let formats = [crate::renderer::OUTPUT_FORMAT];
    Pipeline::graphics(
        device,
        &vs,
        &fs,
        &input,
        &formats,
        DEPTH_FORMAT,
        &set,
        push,
        &spec_constants(specular, features),
        &format!("raster colour {method:?} {specular:?}"),
    )
}

/// Records the pass into the output image (COLOR_ATTACHMENT_OPTIMAL) and depth: each
/// (method, ranges, pipeline, set) in turn within one rendering instance. `over_deferred`: the image
/// and depth already hold the deferred half of the frame (load them) instead of being cleared.
#[allow(clippy::too_many_arguments)]
pub fn record(
    device: &Device,
    cmd: vk::CommandBuffer,
    targets: &FrameTargets,
    scene: &GpuScene,
    draws: &[(ShadingMethod, &[&MeshRange], &Pipeline, vk::DescriptorSet)],
    params: &RasterParams,
    background: [f32; 4],
    over_deferred: bool,
) {
    let color = [vk::RenderingAttachmentInfo::default()
        .image_view(targets.output.view)
        .image_layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL)
        .load_op(if over_deferred { vk::AttachmentLoadOp::LOAD } else { vk::AttachmentLoadOp::CLEAR })
        .store_op(vk::AttachmentStoreOp::STORE)
        .clear_value(vk::ClearValue { color: vk::ClearColorValue { float32: background } })];
    let depth = super::gbuffer::depth_attachment(targets, over_deferred, false);
    let area = vk::Rect2D { offset: vk::Offset2D::default(), extent: targets.extent };
    let rendering =
        vk::RenderingInfo::default().render_area(area).layer_count(1).color_attachments(&color).depth_attachment(&depth);
    let both = vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT;
    // SAFETY: `cmd` is recording outside a rendering instance.
    unsafe { device.raw.cmd_begin_rendering(cmd, &rendering) };
    super::gbuffer::bind_scene(device, cmd, targets.extent, scene);
    for (method, ranges, pipeline, set) in draws {
        // SAFETY: inside the rendering instance; pipeline and set are live.
        unsafe {
            device.raw.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::GRAPHICS, pipeline.raw);
            device.raw.cmd_bind_descriptor_sets(cmd, vk::PipelineBindPoint::GRAPHICS, pipeline.layout, 0, &[*set], &[]);
        }
        for r in ranges.iter() {
            // Flat reads its triangle's colour at (draw's first triangle + gl_PrimitiveID).
            let mut p = *params;
            p.counts[2] = if *method == ShadingMethod::Flat { r.first_index / 3 } else { 0 };
            // SAFETY: as above; the push range covers RasterParams.
            unsafe { device.raw.cmd_push_constants(cmd, pipeline.layout, both, 0, bytemuck::bytes_of(&p)) };
            super::gbuffer::draw_ranges(device, cmd, &[r]);
        }
    }
    // SAFETY: the rendering instance begun above.
    unsafe { device.raw.cmd_end_rendering(cmd) };
}
