//! G-buffer pass (glsl/gbuffer.vert, glsl/gbuffer.frag): rasterises the whole scene in one indexed
//! draw into camera-relative position, normal, material word and reversed-Z depth.

use crate::error::Result;
use crate::gbuffer_layout::{GBufferLayout, DEPTH_FORMAT, MATERIAL_FORMAT};
use crate::gpu_types::GBufferParams;
use crate::renderer::{FrameTargets, GpuScene};
use crate::scene::{MeshRange, Vertex};
use crate::shaders::spirv;
use crate::vulkan::pipeline::{binding, Pipeline, ShaderModule};
use crate::vulkan::Device;
use ash::vk;
use std::sync::Arc;

pub fn create_pipeline(device: &Arc<Device>, layout: GBufferLayout) -> Result<Pipeline> {
    let vs = ShaderModule::new(device, spirv("gbuffer.vert")?, "gbuffer.vert")?;
    let fs_name = format!("gbuffer.frag.{}", layout.shader_suffix());
    let fs = ShaderModule::new(device, spirv(&fs_name)?, &fs_name)?;
    let (bindings, attributes) = vertex_input(true);
    let vertex_input = vk::PipelineVertexInputStateCreateInfo::default()
        .vertex_binding_descriptions(&bindings)
        .vertex_attribute_descriptions(&attributes);
    let set = [binding(0, vk::DescriptorType::STORAGE_BUFFER, vk::ShaderStageFlags::FRAGMENT)];
    let push = vk::PushConstantRange {
        stage_flags: vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT,
        offset: 0,
        size: std::mem::size_of::<GBufferParams>() as u32,
    };
    Pipeline::graphics(
        device,
        &vs,
        &fs,
        &vertex_input,
        &[layout.position_format(), layout.normal_format(), MATERIAL_FORMAT],
        DEPTH_FORMAT,
        &set,
        push,
        &[],
        &format!("gbuffer pipeline {}", layout.shader_suffix()),
    )
}

/// One interleaved binding: position (vec3, location 0), normal (vec3, location 1), material index
/// (uint, location 2) — `Vertex`. Passes that light before rasterising leave the normal out
/// (an attribute the shader does not read costs fetches, and the validation layer warns about it).
pub fn vertex_input(with_normal: bool) -> ([vk::VertexInputBindingDescription; 1], Vec<vk::VertexInputAttributeDescription>) {
    let attribute = |location, format, offset| vk::VertexInputAttributeDescription { location, binding: 0, format, offset };
    let mut attributes = vec![attribute(0, vk::Format::R32G32B32_SFLOAT, 0)];
    if with_normal {
        attributes.push(attribute(1, vk::Format::R32G32B32_SFLOAT, 12));
    }
    attributes.push(attribute(2, vk::Format::R32_UINT, 24));
    (
        [vk::VertexInputBindingDescription {
            binding: 0,
            stride: std::mem::size_of::<Vertex>() as u32,
            input_rate: vk::VertexInputRate::VERTEX,
        }],
        attributes,
    )
}

/// Reversed-Z depth: cleared to 0 (infinitely far); the pipelines keep fragments with GREATER depth.
/// `load`: keep what an earlier pass wrote; `store`: keep it for a later pass.
pub fn depth_attachment(targets: &FrameTargets, load: bool, store: bool) -> vk::RenderingAttachmentInfo<'static> {
    vk::RenderingAttachmentInfo::default()
        .image_view(targets.depth.view)
        .image_layout(vk::ImageLayout::DEPTH_ATTACHMENT_OPTIMAL)
        .load_op(if load { vk::AttachmentLoadOp::LOAD } else { vk::AttachmentLoadOp::CLEAR })
        .store_op(if store { vk::AttachmentStoreOp::STORE } else { vk::AttachmentStoreOp::DONT_CARE })
        .clear_value(vk::ClearValue { depth_stencil: vk::ClearDepthStencilValue { depth: 0.0, stencil: 0 } })
}

/// One indexed draw per mesh range (all within one dynamic-rendering instance).
pub fn draw_ranges(device: &Device, cmd: vk::CommandBuffer, ranges: &[&MeshRange]) {
    for r in ranges {
        // SAFETY: `cmd` is recording inside a rendering instance with pipeline and buffers bound;
        // the ranges were validated against the index buffer.
        unsafe { device.raw.cmd_draw_indexed(cmd, r.index_count, 1, r.first_index, 0, 0) };
    }
}

/// Sets viewport and scissor to the whole image and binds the scene's vertex and index buffers.
pub fn bind_scene(device: &Device, cmd: vk::CommandBuffer, extent: vk::Extent2D, scene: &GpuScene) {
    let area = vk::Rect2D { offset: vk::Offset2D::default(), extent };
    let viewport =
        vk::Viewport { x: 0.0, y: 0.0, width: extent.width as f32, height: extent.height as f32, min_depth: 0.0, max_depth: 1.0 };
    // SAFETY: `cmd` is recording; the buffers live until the frame's fence signals.
    unsafe {
        device.raw.cmd_set_viewport(cmd, 0, &[viewport]);
        device.raw.cmd_set_scissor(cmd, 0, &[area]);
        device.raw.cmd_bind_vertex_buffers(cmd, 0, &[scene.vertices.raw], &[0]);
        device.raw.cmd_bind_index_buffer(cmd, scene.indices.raw, 0, vk::IndexType::UINT32);
    }
}

/// Records the pass over `ranges`. The targets must be in COLOR_ATTACHMENT_OPTIMAL /
/// DEPTH_ATTACHMENT_OPTIMAL. `keep_depth`: store depth for a raster pass that follows.
#[allow(clippy::too_many_arguments)]
pub fn record(
    device: &Device,
    cmd: vk::CommandBuffer,
    pipeline: &Pipeline,
    set: vk::DescriptorSet,
    targets: &FrameTargets,
    scene: &GpuScene,
    ranges: &[&MeshRange],
    keep_depth: bool,
    params: &GBufferParams,
) {
    let color = |view: vk::ImageView, clear: vk::ClearColorValue| {
        vk::RenderingAttachmentInfo::default()
            .image_view(view)
            .image_layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL)
            .load_op(vk::AttachmentLoadOp::CLEAR)
            .store_op(vk::AttachmentStoreOp::STORE)
            .clear_value(vk::ClearValue { color: clear })
    };
    let zero = vk::ClearColorValue { float32: [0.0; 4] };
    // All ones in the material word marks "no geometry": the lighting pass writes the background there.
    let no_geometry = vk::ClearColorValue { uint32: [u32::MAX; 4] };
    let colors =
        [color(targets.position.view, zero), color(targets.normal.view, zero), color(targets.material.view, no_geometry)];
    let depth = depth_attachment(targets, false, keep_depth);
    let area = vk::Rect2D { offset: vk::Offset2D::default(), extent: targets.extent };
    let rendering =
        vk::RenderingInfo::default().render_area(area).layer_count(1).color_attachments(&colors).depth_attachment(&depth);
    // SAFETY: `cmd` is recording; every handle is live until the frame's fence signals.
    unsafe {
        device.raw.cmd_begin_rendering(cmd, &rendering);
        device.raw.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::GRAPHICS, pipeline.raw);
        device.raw.cmd_bind_descriptor_sets(cmd, vk::PipelineBindPoint::GRAPHICS, pipeline.layout, 0, &[set], &[]);
        device.raw.cmd_push_constants(
            cmd,
            pipeline.layout,
            vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT,
            0,
            bytemuck::bytes_of(params),
        );
    }
    bind_scene(device, cmd, targets.extent, scene);
    draw_ranges(device, cmd, ranges);
    // SAFETY: the rendering instance begun above.
    unsafe { device.raw.cmd_end_rendering(cmd) };
}
