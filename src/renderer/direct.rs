//! Flat, Gouraud and forward shading: [surface lighting compute →] colour raster pass → readback.
//! The lit image is the raster pass's colour attachment; no G-buffer is written.

use super::context::PipelineKey;
use super::frame::{record_readback, FrameInputs};
use super::Context;
use crate::error::Result;
use crate::gpu_types::{RasterParams, SurfaceParams};
use crate::options::ShadingMethod;
use crate::passes;
use crate::vulkan::barrier::{self, ImageTransition};
use crate::vulkan::descriptors::{DescriptorPool, Resource};
use crate::vulkan::query::TimestampPool;
use crate::vulkan::{Buffer, MemoryLocation};
use ash::vk;
use vk::{AccessFlags2 as A, ImageLayout as L, PipelineStageFlags2 as S};

impl Context {
    pub(crate) fn record_direct(&self, f: &FrameInputs, timestamps: &mut TimestampPool) -> Result<()> {
        let device = &self.device;
        let (options, targets, gpu) = (f.options, f.targets, f.gpu);
        let method = options.shading;
        if method == ShadingMethod::Flat && !device.info.geometry_shader {
            return Err(crate::error::Error::Vulkan(format!("flat shading reads gl_PrimitiveID, which needs the geometryShader feature; {} lacks it", device.info.name)));
        }
        // Flat lights triangles, Gouraud lights vertices; forward lights nothing before rasterising.
        let elements = match method {
            ShadingMethod::Flat => gpu.index_count / 3,
            ShadingMethod::Gouraud => gpu.vertex_count,
            _ => 0,
        };
        let surface_pipeline = if elements > 0 { Some(self.pipeline(PipelineKey::SurfaceLighting(method, options.specular, f.features))?) } else { None };
        let raster_pipeline = self.pipeline(PipelineKey::RasterColor(method, options.specular, f.features))?;
        // Two colours (front, back) per element, written and read only by the GPU.
        let colors = Buffer::new(device, elements as u64 * 32, vk::BufferUsageFlags::STORAGE_BUFFER, MemoryLocation::GpuOnly, "element colours")?;
        let pool = DescriptorPool::new(device, 2, "direct frame descriptors")?;
        let surface_set = match &surface_pipeline {
            Some(p) => Some(pool.set(
                p.set_layout,
                &[Resource::StorageBuffer(&gpu.vertices), Resource::StorageBuffer(&gpu.indices), Resource::StorageBuffer(&gpu.materials), Resource::StorageBuffer(&f.lights), Resource::StorageBuffer(&colors)],
                "surface lighting set",
            )?),
            None => None,
        };
        let raster_set = pool.set(raster_pipeline.set_layout, &[Resource::StorageBuffer(&colors), Resource::StorageBuffer(&gpu.materials), Resource::StorageBuffer(&f.lights)], "raster colour set")?;
        let surface_params = SurfaceParams { eye: f.eye, ambient: f.ambient, counts: [elements, f.light_count, 0, 0] };
        let raster_params = RasterParams { view_proj: f.view_proj, eye: f.eye, ambient: f.ambient, counts: [0, f.light_count, 0, 0] };

        self.commands.run("direct frame", |cmd| {
            timestamps.reset(cmd);
            if let (Some(p), Some(set)) = (&surface_pipeline, surface_set) {
                timestamps.begin(cmd, if method == ShadingMethod::Flat { "triangle lighting" } else { "vertex lighting" });
                passes::surface_lighting::record(device, cmd, p, set, &surface_params);
                timestamps.end(cmd);
                // Compute writes of the colours → vertex (Gouraud) or fragment (flat) shader reads.
                barrier::memory(device, cmd, (S::COMPUTE_SHADER, A::SHADER_STORAGE_WRITE), (S::VERTEX_SHADER | S::FRAGMENT_SHADER, A::SHADER_STORAGE_READ));
            }
            let undefined = (S::NONE, A::NONE, L::UNDEFINED);
            let attach = (S::COLOR_ATTACHMENT_OUTPUT, A::COLOR_ATTACHMENT_WRITE, L::COLOR_ATTACHMENT_OPTIMAL);
            let depth = (S::EARLY_FRAGMENT_TESTS | S::LATE_FRAGMENT_TESTS, A::DEPTH_STENCIL_ATTACHMENT_READ | A::DEPTH_STENCIL_ATTACHMENT_WRITE, L::DEPTH_ATTACHMENT_OPTIMAL);
            barrier::images(device, cmd, &[ImageTransition { image: &targets.output, from: undefined, to: attach }, ImageTransition { image: &targets.depth, from: undefined, to: depth }]);
            timestamps.begin(cmd, "raster");
            passes::raster_color::record(device, cmd, &raster_pipeline, raster_set, targets, gpu, &raster_params, f.background);
            timestamps.end(cmd);
            record_readback(self, cmd, targets, attach, timestamps, &[]);
        })?;
        Ok(())
    }
}
