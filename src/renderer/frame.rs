//! One frame: record G-buffer → lighting → readback in one command buffer, submit, wait, read back.

use super::context::PipelineKey;
use super::{Context, FrameTargets, GpuScene};
use crate::camera::View;
use crate::error::{Error, Result};
use crate::gbuffer_layout::GBufferLayout;
use crate::gpu_types::{lights_for_view, GBufferParams, LightingParams};
use crate::options::RenderOptions;
use crate::passes;
use crate::scene::Scene;
use crate::vulkan::barrier::{self, ImageTransition};
use crate::vulkan::descriptors::{DescriptorPool, Resource};
use crate::vulkan::query::TimestampPool;
use crate::vulkan::{Buffer, MemoryLocation};
use ash::vk;
use vk::{AccessFlags2 as A, ImageLayout as L, PipelineStageFlags2 as S};

/// The lit image and what was measured while making it.
pub struct RenderOutput {
    pub width: u32,
    pub height: u32,
    /// Linear RGBA, row-major, top row first.
    pub pixels: Vec<[f32; 4]>,
    /// GPU time per pass in milliseconds, in recording order.
    pub pass_ms: Vec<(&'static str, f64)>,
    pub gbuffer: Option<GBufferReadback>,
}

/// The G-buffer as the lighting pass saw it, decoded to f32 on the host.
pub struct GBufferReadback {
    pub position: Vec<[f32; 3]>,
    pub normal: Vec<[f32; 3]>,
    /// Material word: index, bit 31 = no usable normal, u32::MAX = no geometry.
    pub material: Vec<u32>,
}

impl Context {
    /// Renders `scene` (uploaded as `gpu`) through `view`.
    pub fn render(&self, scene: &Scene, gpu: &GpuScene, view: &View, options: &RenderOptions) -> Result<RenderOutput> {
        options.validate(self.device.info.max_image_dimension_2d)?;
        let targets = FrameTargets::new(self, options.width, options.height, options.layout)?;
        self.render_into(scene, gpu, view, options, &targets)
    }

    /// As [`render`](Self::render), into targets the caller keeps between frames of one size.
    pub fn render_into(&self, scene: &Scene, gpu: &GpuScene, view: &View, options: &RenderOptions, targets: &FrameTargets) -> Result<RenderOutput> {
        if (targets.extent.width, targets.extent.height) != (options.width, options.height) || targets.layout != options.layout {
            return Err(Error::Options("frame targets do not match the render options".into()));
        }
        let device = &self.device;
        let gbuffer_pipeline = self.pipeline(PipelineKey::GBuffer(options.layout, options.specular))?;
        let lighting_pipeline = self.pipeline(PipelineKey::Lighting(options.layout, options.specular))?;

        // Per-frame data: camera-relative lights in a host-visible buffer (rewritten every frame, read
        // once by the GPU: device-local memory would not pay for its staging copy).
        let eye = view.eye();
        let lights = lights_for_view(scene, eye);
        let light_buffer = Buffer::new(device, std::mem::size_of_val(lights.as_slice()) as u64, vk::BufferUsageFlags::STORAGE_BUFFER, MemoryLocation::CpuToGpu, "frame lights")?;
        light_buffer.write(&lights)?;

        let pool = DescriptorPool::new(device, 2, "frame descriptors")?;
        let gbuffer_set = pool.set(gbuffer_pipeline.set_layout, &[Resource::StorageBuffer(&gpu.materials)], "gbuffer set")?;
        let lighting_set = pool.set(
            lighting_pipeline.set_layout,
            &[
                Resource::StorageImage(&targets.position),
                Resource::StorageImage(&targets.normal),
                Resource::StorageImage(&targets.material),
                Resource::StorageImage(&targets.output),
                Resource::StorageBuffer(&light_buffer),
                Resource::StorageBuffer(&gpu.materials),
            ],
            "lighting set",
        )?;

        // The view matrix without translation: the vertex shader subtracts the eye itself.
        let mut rotation = view.world_to_camera();
        rotation.w_axis = glam::DVec4::W;
        let view_proj = (view.projection_matrix() * rotation).as_mat4();
        let gbuffer_params = GBufferParams { view_proj: view_proj.to_cols_array(), eye: [eye.x as f32, eye.y as f32, eye.z as f32, 0.0] };
        let lighting_params = LightingParams {
            ambient: [scene.ambient.x as f32, scene.ambient.y as f32, scene.ambient.z as f32, 0.0],
            background: [scene.background.x as f32, scene.background.y as f32, scene.background.z as f32, 1.0],
            size: [options.width, options.height, lights.len() as u32, 0],
        };
        let gbuffer_readback = if options.read_gbuffer { Some(GBufferBuffers::new(self, targets)?) } else { None };

        let mut timestamps = TimestampPool::new(device, 3)?;
        self.commands.run("frame", |cmd| {
            timestamps.reset(cmd);
            // G-buffer images start UNDEFINED (contents discarded: the pass clears them) and become
            // attachments; depth likewise.
            let attach = (S::COLOR_ATTACHMENT_OUTPUT, A::COLOR_ATTACHMENT_WRITE, L::COLOR_ATTACHMENT_OPTIMAL);
            let undefined = (S::NONE, A::NONE, L::UNDEFINED);
            let depth_attach = (S::EARLY_FRAGMENT_TESTS | S::LATE_FRAGMENT_TESTS, A::DEPTH_STENCIL_ATTACHMENT_READ | A::DEPTH_STENCIL_ATTACHMENT_WRITE, L::DEPTH_ATTACHMENT_OPTIMAL);
            let to_attach = |image| ImageTransition { image, from: undefined, to: attach };
            barrier::images(device, cmd, &[to_attach(&targets.position), to_attach(&targets.normal), to_attach(&targets.material), ImageTransition { image: &targets.depth, from: undefined, to: depth_attach }]);

            timestamps.begin(cmd, "gbuffer");
            passes::gbuffer::record(device, cmd, &gbuffer_pipeline, gbuffer_set, targets, gpu, &gbuffer_params);
            timestamps.end(cmd);

            // Attachment writes must be visible to the compute shader's storage-image reads; GENERAL is
            // the layout storage images need. The output image goes UNDEFINED → GENERAL for writing.
            let storage_read = (S::COMPUTE_SHADER, A::SHADER_STORAGE_READ, L::GENERAL);
            let gbuf_to_compute = |image| ImageTransition { image, from: attach, to: storage_read };
            let mut to_compute = vec![gbuf_to_compute(&targets.position), gbuf_to_compute(&targets.normal), gbuf_to_compute(&targets.material)];
            to_compute.push(ImageTransition { image: &targets.output, from: undefined, to: (S::COMPUTE_SHADER, A::SHADER_STORAGE_WRITE, L::GENERAL) });
            barrier::images(device, cmd, &to_compute);

            timestamps.begin(cmd, "lighting");
            passes::lighting::record(device, cmd, &lighting_pipeline, lighting_set, &lighting_params);
            timestamps.end(cmd);

            // Compute writes → transfer reads, and the layout copies read from.
            let mut to_copy = vec![ImageTransition { image: &targets.output, from: (S::COMPUTE_SHADER, A::SHADER_STORAGE_WRITE, L::GENERAL), to: (S::COPY, A::TRANSFER_READ, L::TRANSFER_SRC_OPTIMAL) }];
            if gbuffer_readback.is_some() {
                let gbuf_to_copy = |image| ImageTransition { image, from: storage_read, to: (S::COPY, A::TRANSFER_READ, L::TRANSFER_SRC_OPTIMAL) };
                to_copy.extend([gbuf_to_copy(&targets.position), gbuf_to_copy(&targets.normal), gbuf_to_copy(&targets.material)]);
            }
            barrier::images(device, cmd, &to_copy);

            timestamps.begin(cmd, "readback");
            passes::readback::record(device, cmd, &targets.output, &targets.readback);
            if let Some(g) = &gbuffer_readback {
                passes::readback::record(device, cmd, &targets.position, &g.position);
                passes::readback::record(device, cmd, &targets.normal, &g.normal);
                passes::readback::record(device, cmd, &targets.material, &g.material);
            }
            timestamps.end(cmd);
            // Transfer writes → host reads after the fence (the fence alone does not make them visible).
            barrier::memory(device, cmd, (S::COPY, A::TRANSFER_WRITE), (S::HOST, A::HOST_READ));
        })?;

        let n = (options.width * options.height) as usize;
        let pixels: Vec<[f32; 4]> = targets.readback.read(n)?;
        let gbuffer = gbuffer_readback.map(|g| g.decode(options.layout, n)).transpose()?;
        Ok(RenderOutput { width: options.width, height: options.height, pixels, pass_ms: timestamps.read()?, gbuffer })
    }
}

struct GBufferBuffers {
    position: Buffer,
    normal: Buffer,
    material: Buffer,
}

impl GBufferBuffers {
    fn new(ctx: &Context, t: &FrameTargets) -> Result<Self> {
        let px = t.extent.width as u64 * t.extent.height as u64;
        let buf = |bpp: u64, name: &str| Buffer::new(&ctx.device, px * bpp, vk::BufferUsageFlags::TRANSFER_DST, MemoryLocation::GpuToCpu, name);
        let (pb, nb) = crate::gbuffer_layout::texel_bytes(t.layout);
        Ok(GBufferBuffers { position: buf(pb, "gbuffer position readback")?, normal: buf(nb, "gbuffer normal readback")?, material: buf(4, "gbuffer material readback")? })
    }

    fn decode(self, layout: GBufferLayout, n: usize) -> Result<GBufferReadback> {
        use crate::gbuffer_layout::{decode_normal, decode_position};
        let (pb, nb) = crate::gbuffer_layout::texel_bytes(layout);
        let pos: Vec<u8> = self.position.read(n * pb as usize)?;
        let nor: Vec<u8> = self.normal.read(n * nb as usize)?;
        Ok(GBufferReadback {
            position: pos.chunks_exact(pb as usize).map(|t| decode_position(layout, t)).collect(),
            normal: nor.chunks_exact(nb as usize).map(|t| decode_normal(layout, t)).collect(),
            material: self.material.read(n)?,
        })
    }
}
