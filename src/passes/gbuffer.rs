//! G-buffer pass (glsl/gbuffer.vert, glsl/gbuffer.frag): rasterises the Phong meshes, one indexed
//! draw per mesh range, into camera-relative position, normal, material word and reversed-Z depth.

use super::plan::FrameInputs;
use super::raster::{self, Load, Store, DEPTH_CLEAR, VERTEX_LAYOUT};
use super::Pass;
use crate::error::Result;
use crate::gbuffer_layout::MATERIAL_FORMAT;
use crate::gpu::interface::material_word::NO_GEOMETRY;
use crate::gpu::reflection::{gbuffer_frag as b, variant};
use crate::gpu::GBufferParams;
use crate::vulkan::pipeline::{GraphicsTargets, Pipeline};
use crate::vulkan::{Access, Device, Use};
use ash::vk;
use std::sync::Arc;

pub struct GBufferPass<'f> {
    f: &'f FrameInputs<'f>,
    pipeline: Arc<Pipeline>,
    set: vk::DescriptorSet,
    params: GBufferParams,
}

impl<'f> GBufferPass<'f> {
    /// None when the frame has no deferred half.
    pub fn new(f: &'f FrameInputs<'f>) -> Result<Option<Self>> {
        if f.lighting.is_none() {
            return Ok(None);
        }
        let layout = f.layout;
        let (vs, fs) = (variant("gbuffer.vert")?, variant(&layout.variant_name("gbuffer.frag"))?);
        let targets = GraphicsTargets {
            color_formats: &[layout.position_format(), layout.normal_format(), MATERIAL_FORMAT],
            depth_format: f.choices.depth_format,
        };
        let name = format!("gbuffer {layout:?} {:?}", f.choices.depth_format);
        let pipeline = f
            .pipelines
            .get(name, |cache, name| Pipeline::graphics(f.device, cache, vs, fs, &VERTEX_LAYOUT, &targets, &[], name))?;
        let set = f.descriptors.set(&pipeline).storage_buffer(b::MATERIALS, &f.scene.materials).write("gbuffer set")?;
        let c = f.constants;
        Ok(Some(GBufferPass {
            f,
            pipeline,
            set,
            params: GBufferParams { view_proj: c.view_proj, eye: c.eye, forward: c.forward },
        }))
    }
}

impl Pass for GBufferPass<'_> {
    fn timestamp(&self) -> Option<&'static str> {
        Some("gbuffer")
    }

    fn uses(&self) -> Vec<Use<'_>> {
        let t = self.f.targets;
        vec![
            // Cleared, then written: the previous contents do not matter (UNDEFINED is fine).
            Use::image(&t.position, Access::ColorAttachmentWrite),
            Use::image(&t.normal, Access::ColorAttachmentWrite),
            Use::image(&t.material, Access::ColorAttachmentWrite),
            Use::image(&t.depth, Access::DepthAttachmentReadWrite),
            // The fragment shader reads each fragment's material (two-sidedness).
            Use::buffer(&self.f.scene.materials, Access::FragmentShaderReadStorage),
        ]
    }

    fn record(&self, device: &Device, cmd: vk::CommandBuffer) {
        let t = self.f.targets;
        let zero = Load::Clear(vk::ClearValue { color: vk::ClearColorValue { float32: [0.0; 4] } });
        // The material word's clear value marks "no geometry": the lighting pass writes the background there.
        let no_geometry = Load::Clear(vk::ClearValue { color: vk::ClearColorValue { uint32: [NO_GEOMETRY; 4] } });
        let color = |image, load| raster::attachment(image, vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL, load, Store::Keep);
        let colors = [color(&t.position, zero), color(&t.normal, zero), color(&t.material, no_geometry)];
        // Depth is kept for the colour raster pass when the frame has one (it depth-tests against it).
        let store = if self.f.meshes.rastered() { Store::Keep } else { Store::Discard };
        let depth = raster::attachment(&t.depth, Access::DepthAttachmentReadWrite.info().layout, DEPTH_CLEAR, store);
        raster::begin_rendering(device, cmd, t.extent, &colors, &depth);
        self.pipeline.bind(cmd, self.set);
        self.pipeline.push(cmd, &self.params);
        raster::bind_scene(device, cmd, t.extent, self.f.scene);
        for range in &self.f.meshes.phong {
            raster::draw(device, cmd, range);
        }
        raster::end_rendering(device, cmd);
    }
}
