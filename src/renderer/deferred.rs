//! Phong interpolation, deferred: G-buffer pass → lighting compute pass → readback.

use super::context::PipelineKey;
use super::frame::{record_readback, FrameInputs};
use super::Context;
use crate::error::Result;
use crate::gbuffer_layout::{decode_normal, decode_position, texel_bytes, GBufferLayout};
use crate::gpu_types::{GBufferParams, LightingParams};
use crate::passes;
use crate::renderer::{FrameTargets, GBufferReadback};
use crate::vulkan::barrier::{self, ImageTransition};
use crate::vulkan::descriptors::{DescriptorPool, Resource};
use crate::vulkan::query::TimestampPool;
use crate::vulkan::{Buffer, MemoryLocation};
use ash::vk;
use vk::{AccessFlags2 as A, ImageLayout as L, PipelineStageFlags2 as S};

impl Context {
    pub(crate) fn record_deferred(&self, f: &FrameInputs, timestamps: &mut TimestampPool) -> Result<Option<GBufferBuffers>> {
        let device = &self.device;
        let (options, targets) = (f.options, f.targets);
        let gbuffer_pipeline = self.pipeline(PipelineKey::GBuffer(options.layout))?;
        let lighting_pipeline = self.pipeline(PipelineKey::Lighting(options.layout, options.specular, f.features, options.culling))?;
        let pool = DescriptorPool::new(device, 2, "deferred frame descriptors")?;
        let gbuffer_set = pool.set(gbuffer_pipeline.set_layout, &[Resource::StorageBuffer(&f.gpu.materials)], "gbuffer set")?;
        let lighting_set = pool.set(
            lighting_pipeline.set_layout,
            &[
                Resource::StorageImage(&targets.position),
                Resource::StorageImage(&targets.normal),
                Resource::StorageImage(&targets.material),
                Resource::StorageImage(&targets.output),
                Resource::StorageBuffer(&f.lights),
                Resource::StorageBuffer(&f.gpu.materials),
            ],
            "lighting set",
        )?;
        let gbuffer_params = GBufferParams { view_proj: f.view_proj, eye: f.eye };
        let lighting_params = LightingParams { ambient: f.ambient, background: f.background, size: [options.width, options.height, f.light_count, 0] };
        let readback = if options.read_gbuffer { Some(GBufferBuffers::new(self, targets)?) } else { None };

        self.commands.run("deferred frame", |cmd| {
            timestamps.reset(cmd);
            // G-buffer images start UNDEFINED (the pass clears them) and become attachments.
            let undefined = (S::NONE, A::NONE, L::UNDEFINED);
            let attach = (S::COLOR_ATTACHMENT_OUTPUT, A::COLOR_ATTACHMENT_WRITE, L::COLOR_ATTACHMENT_OPTIMAL);
            let depth = (S::EARLY_FRAGMENT_TESTS | S::LATE_FRAGMENT_TESTS, A::DEPTH_STENCIL_ATTACHMENT_READ | A::DEPTH_STENCIL_ATTACHMENT_WRITE, L::DEPTH_ATTACHMENT_OPTIMAL);
            let to_attach = |image| ImageTransition { image, from: undefined, to: attach };
            barrier::images(device, cmd, &[to_attach(&targets.position), to_attach(&targets.normal), to_attach(&targets.material), ImageTransition { image: &targets.depth, from: undefined, to: depth }]);

            timestamps.begin(cmd, "gbuffer");
            passes::gbuffer::record(device, cmd, &gbuffer_pipeline, gbuffer_set, targets, f.gpu, &gbuffer_params);
            timestamps.end(cmd);

            // Attachment writes → the compute shader's storage-image reads, in GENERAL (the layout
            // storage images need); the output image goes UNDEFINED → GENERAL for writing.
            let storage_read = (S::COMPUTE_SHADER, A::SHADER_STORAGE_READ, L::GENERAL);
            let storage_write = (S::COMPUTE_SHADER, A::SHADER_STORAGE_WRITE, L::GENERAL);
            let to_compute = |image| ImageTransition { image, from: attach, to: storage_read };
            barrier::images(device, cmd, &[to_compute(&targets.position), to_compute(&targets.normal), to_compute(&targets.material), ImageTransition { image: &targets.output, from: undefined, to: storage_write }]);

            timestamps.begin(cmd, "lighting");
            passes::lighting::record(device, cmd, &lighting_pipeline, lighting_set, &lighting_params);
            timestamps.end(cmd);

            let mut extra = Vec::new();
            if let Some(g) = &readback {
                // The G-buffer, read by the compute pass, is copied out too (tests).
                let to_copy = |image| ImageTransition { image, from: storage_read, to: (S::COPY, A::TRANSFER_READ, L::TRANSFER_SRC_OPTIMAL) };
                barrier::images(device, cmd, &[to_copy(&targets.position), to_copy(&targets.normal), to_copy(&targets.material)]);
                extra = vec![(&targets.position, &g.position), (&targets.normal, &g.normal), (&targets.material, &g.material)];
            }
            record_readback(self, cmd, targets, storage_write, timestamps, &extra);
        })?;
        Ok(readback)
    }
}

pub(crate) struct GBufferBuffers {
    position: Buffer,
    normal: Buffer,
    material: Buffer,
}

impl GBufferBuffers {
    fn new(ctx: &Context, t: &FrameTargets) -> Result<Self> {
        let px = t.extent.width as u64 * t.extent.height as u64;
        let buf = |bpp: u64, name: &str| Buffer::new(&ctx.device, px * bpp, vk::BufferUsageFlags::TRANSFER_DST, MemoryLocation::GpuToCpu, name);
        let (pb, nb) = texel_bytes(t.layout);
        Ok(GBufferBuffers { position: buf(pb, "gbuffer position readback")?, normal: buf(nb, "gbuffer normal readback")?, material: buf(4, "gbuffer material readback")? })
    }

    pub(crate) fn decode(self, layout: GBufferLayout, n: usize) -> Result<GBufferReadback> {
        let (pb, nb) = texel_bytes(layout);
        let pos: Vec<u8> = self.position.read(n * pb as usize)?;
        let nor: Vec<u8> = self.normal.read(n * nb as usize)?;
        Ok(GBufferReadback {
            position: pos.chunks_exact(pb as usize).map(|t| decode_position(layout, t)).collect(),
            normal: nor.chunks_exact(nb as usize).map(|t| decode_normal(layout, t)).collect(),
            material: self.material.read(n)?,
        })
    }
}
