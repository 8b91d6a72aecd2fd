//! One frame: upload the per-frame data, record the plan's passes in one command buffer (record.rs),
//! submit, wait, read back.

use super::{Context, FrameTargets, GpuScene};
use crate::camera::View;
use crate::error::{Error, Result};
use crate::gpu_types::{lights_for_view, v4, CameraParams, SceneFeatures};
use crate::options::{RenderOptions, Shading};
use crate::passes;
use crate::passes::lighting::UNROLLED_MAX_LIGHTS;
use crate::scene::Scene;
use crate::vulkan::barrier::{self, ImageTransition};
use crate::vulkan::query::{PassStats, TimestampPool};
use crate::vulkan::{Buffer, MemoryLocation};
use ash::vk;
use vk::{AccessFlags2 as A, ImageLayout as L, PipelineStageFlags2 as S};

/// The lit image and what was measured while making it.
pub struct RenderOutput {
    pub width: u32,
    pub height: u32,
    /// Linear RGBA, row-major, top row first.
    pub pixels: Vec<[f32; 4]>,
    /// Time and shader invocations per pass, in recording order.
    pub passes: Vec<PassStats>,
    pub gbuffer: Option<GBufferReadback>,
}

/// The G-buffer as the lighting pass saw it, decoded to f32 on the host.
pub struct GBufferReadback {
    pub position: Vec<[f32; 3]>,
    pub normal: Vec<[f32; 3]>,
    /// Material word: index, bit 31 = no usable normal, u32::MAX = no geometry.
    pub material: Vec<u32>,
    /// The position and normal images as the GPU stored them (texels of `layout`, row-major).
    pub encoded: EncodedGBuffer,
}

/// The G-buffer's position and normal images, undecoded: what the lighting pass reads.
pub struct EncodedGBuffer {
    pub layout: crate::gbuffer_layout::GBufferLayout,
    pub position: Vec<u8>,
    pub normal: Vec<u8>,
}

/// What every method's recording needs for one frame.
pub(crate) struct FrameInputs<'a> {
    pub gpu: &'a GpuScene,
    pub targets: &'a FrameTargets,
    pub options: &'a RenderOptions,
    pub view: &'a View,
    /// World → camera rotation × projection (positions are made camera-relative in the shaders).
    pub view_proj: [f32; 16],
    pub eye: [f32; 4],
    /// The camera's unit viewing direction, axes and projection (depth-only positions).
    pub forward: [f32; 4],
    pub camera: CameraParams,
    pub ambient: [f32; 4],
    pub background: [f32; 4],
    /// Directional, point, smooth-spot and exponent-spot lights (the buffer holds them in that
    /// order, padded after them; see [`FrameInputs::light_count`]).
    pub light_kinds: [u32; 4],
    /// Features the pipelines are specialised to (all on when specialisation is off).
    pub features: SceneFeatures,
    /// Camera-relative lights, written by the host for this frame.
    pub lights: Buffer,
}

impl Context {
    /// Renders `scene` (uploaded as `gpu`) through `view`.
    pub fn render(&self, scene: &Scene, gpu: &GpuScene, view: &View, options: &RenderOptions) -> Result<RenderOutput> {
        crate::options::check_size(view.width, view.height, self.device.info.max_image_dimension_2d)?;
        let targets = FrameTargets::new(self, view.width, view.height, options.layout)?;
        self.render_into(scene, gpu, view, options, &targets)
    }

    /// As [`render`](Self::render), into targets the caller keeps between frames of one size.
    pub fn render_into(
        &self,
        scene: &Scene,
        gpu: &GpuScene,
        view: &View,
        options: &RenderOptions,
        targets: &FrameTargets,
    ) -> Result<RenderOutput> {
        if (targets.extent.width, targets.extent.height) != (view.width, view.height) || targets.layout != options.layout {
            return Err(Error::Options("frame targets do not match the render options".into()));
        }
        // Lights are rewritten every frame and read once by the GPU: host-visible memory, no staging.
        let eye = view.eye();
        let mut lights = lights_for_view(scene, eye);
        let light_kinds = crate::gpu_types::kind_counts(&lights);
        // Padded with zeroed (never read) lights to at least UNROLLED_MAX_LIGHTS, so that the
        // lighting pass's uniform-buffer view of the first lights always has its declared size.
        lights.resize(lights.len().max(UNROLLED_MAX_LIGHTS as usize), bytemuck::Zeroable::zeroed());
        let usage = vk::BufferUsageFlags::STORAGE_BUFFER | vk::BufferUsageFlags::UNIFORM_BUFFER;
        let light_buffer = Buffer::new(
            &self.device,
            std::mem::size_of_val(lights.as_slice()) as u64,
            usage,
            MemoryLocation::CpuToGpu,
            "frame lights",
        )?;
        light_buffer.write(&lights)?;
        // The view matrix without translation: the shaders subtract the eye themselves.
        let mut rotation = view.world_to_camera();
        rotation.w_axis = glam::DVec4::W;
        let frame = FrameInputs {
            gpu,
            targets,
            options,
            view,
            view_proj: (view.projection_matrix() * rotation).as_mat4().to_cols_array(),
            eye: v4(eye, 0.0),
            forward: v4(-view.camera_to_world.z_axis.truncate().normalize(), 0.0),
            camera: CameraParams::new(view),
            ambient: v4(scene.ambient, 0.0),
            background: v4(scene.background, 1.0),
            light_kinds,
            features: if options.specialization.scene_features { SceneFeatures::of(scene) } else { SceneFeatures::all() },
            lights: light_buffer,
        };

        let plan = match &options.shading {
            Shading::Plan(plan) => plan.clone(),
            Shading::Auto { tolerance } => crate::auto::choose(scene, &gpu.meshes, view, options.specular, *tolerance)
                .into_iter()
                .map(|c| c.method)
                .collect(),
            Shading::All(method) => vec![*method; gpu.meshes.len()],
        };
        let mut timestamps = TimestampPool::new(&self.device, 8)?;
        let gbuffer_readback = self.record_frame(&frame, &plan, &mut timestamps)?;
        let n = (view.width * view.height) as usize;
        let pixels: Vec<[f32; 4]> = targets.readback.read(n)?;
        let gbuffer = gbuffer_readback.map(|g| g.decode(options.layout, view)).transpose()?;
        let passes = timestamps.read()?;
        Ok(RenderOutput { width: view.width, height: view.height, pixels, passes, gbuffer })
    }
}

impl FrameInputs<'_> {
    pub(crate) fn light_count(&self) -> u32 {
        self.light_kinds.iter().sum()
    }

    /// The colour the lighting pass writes where there is no geometry: the background, clamped as
    /// sanitize() in lighting.glsl clamps it, alpha 1.
    pub(crate) fn background_texel(&self) -> [f32; 4] {
        let b = |c: f32| if c.is_nan() { 0.0 } else { c.clamp(0.0, f32::MAX) };
        [b(self.background[0]), b(self.background[1]), b(self.background[2]), 1.0]
    }
}

/// The end of every frame: the lit image (in `from`) goes to TRANSFER_SRC and is copied to the
/// readback buffer; `extra` images (already in TRANSFER_SRC) are copied too.
pub(crate) fn record_readback(
    ctx: &Context,
    cmd: vk::CommandBuffer,
    targets: &FrameTargets,
    from: (S, A, L),
    timestamps: &mut TimestampPool,
    extra: &[(&crate::vulkan::Image, &Buffer)],
) {
    let device = &ctx.device;
    // Shader or attachment writes → transfer reads, in the layout copies read from.
    barrier::images(
        device,
        cmd,
        &[ImageTransition { image: &targets.output, from, to: (S::COPY, A::TRANSFER_READ, L::TRANSFER_SRC_OPTIMAL) }],
    );
    timestamps.begin(cmd, "readback");
    passes::readback::record(device, cmd, &targets.output, &targets.readback);
    for (image, buffer) in extra {
        passes::readback::record(device, cmd, image, buffer);
    }
    timestamps.end(cmd);
    // Transfer writes → host reads after the fence (the fence alone does not make them visible).
    barrier::memory(device, cmd, (S::COPY, A::TRANSFER_WRITE), (S::HOST, A::HOST_READ));
}
