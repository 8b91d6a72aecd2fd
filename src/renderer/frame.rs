//! One frame, top to bottom: choose what to draw how, write the lights, record the passes in the
//! order their data flows, submit, wait, read back.

use super::frame_resources::FrameResources;
use super::Context;
use crate::camera::View;
use crate::error::{Error, Result};
use crate::gbuffer_layout::texel_bytes;
use crate::gpu::interface::UNIFORM_LIGHTS;
use crate::gpu::lights::{kind_counts, lights_for_view};
use crate::gpu::SceneFeatures;
use crate::options::{check_size, RenderOptions, Shading, ShadingMethod};
use crate::passes::background::BackgroundClear;
use crate::passes::gbuffer::GBufferPass;
use crate::passes::lighting::{LightingPass, LightingPlan};
use crate::passes::raster_color::RasterColorPass;
use crate::passes::readback::{GBufferReadback, ReadbackPass};
use crate::passes::surface_lighting::{self, SurfaceLightingPass};
use crate::passes::tile_culling::TileCullingPass;
use crate::passes::{FrameConstants, FrameInputs, MeshPlan, Recorder};
use crate::resources::{FrameBufferSizes, FrameTargets, GpuScene};
use crate::scene::Scene;
use crate::vulkan::query::PassStats;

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

impl Context {
    /// Renders `scene` (uploaded as `gpu`) through `view`.
    pub fn render(&self, scene: &Scene, gpu: &GpuScene, view: &View, options: &RenderOptions) -> Result<RenderOutput> {
        check_size(view.width, view.height, self.device.info.max_image_dimension_2d)?;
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
            return Err(Error::Options("frame targets do not match the view's size and the options' G-buffer layout".into()));
        }
        // What to draw how.
        let methods = match &options.shading {
            Shading::All(method) => vec![*method; gpu.meshes.len()],
            Shading::Auto { tolerance } => crate::auto::choose(scene, &gpu.meshes, view, options.specular, *tolerance)
                .into_iter()
                .map(|c| c.method)
                .collect(),
            Shading::Plan(plan) => plan.clone(),
        };
        let meshes = MeshPlan::new(&gpu.meshes, &methods)?;
        let mut lights = lights_for_view(scene, view.eye());
        let light_kinds = kind_counts(&lights);
        // Padded with zeroed (never read) lights to at least UNIFORM_LIGHTS, so that the lighting
        // pass's uniform-buffer view of the first lights always has its declared size.
        lights.resize(lights.len().max(UNIFORM_LIGHTS as usize), bytemuck::Zeroable::zeroed());
        let features = if options.specialization.scene_features { SceneFeatures::of(scene) } else { SceneFeatures::all() };
        let constants = FrameConstants::new(scene, view);
        let lighting = LightingPlan::new(&self.device.info, gpu, view, options, &meshes, light_kinds, &constants);

        // The frame's buffers, sized for it; the lights written by the host before the submit.
        let mut frame = self.frame();
        let FrameResources { commands, descriptors, timestamps, buffers } = &mut *frame;
        descriptors.reset()?;
        let texels = view.width as u64 * view.height as u64;
        let (position, normal) = texel_bytes(options.layout);
        buffers.prepare(
            &self.device,
            &FrameBufferSizes {
                lights: std::mem::size_of_val(lights.as_slice()) as u64,
                tile_lists: lighting.as_ref().map_or(4, LightingPlan::tile_list_bytes),
                vertex_colors: if meshes.gouraud.is_empty() { 0 } else { surface_lighting::color_bytes(gpu.vertex_count as u64) },
                triangle_colors: if meshes.flat.is_empty() {
                    0
                } else {
                    surface_lighting::color_bytes(gpu.index_count as u64 / 3)
                },
                gbuffer_readback: options.read_gbuffer.then_some([texels * position, texels * normal, texels * 4]),
            },
        )?;
        buffers.lights().write(&lights)?;

        let f = FrameInputs {
            device: &self.device,
            pipelines: &self.pipelines,
            descriptors,
            scene: gpu,
            targets,
            buffers,
            view,
            options,
            meshes: &meshes,
            constants: &constants,
            features,
            light_kinds,
            lighting: lighting.as_ref(),
        };
        // The passes, in the order their data flows; a pass the frame does not need is None.
        let vertex_lighting = SurfaceLightingPass::new(&f, ShadingMethod::Gouraud)?;
        let triangle_lighting = SurfaceLightingPass::new(&f, ShadingMethod::Flat)?;
        let gbuffer = GBufferPass::new(&f)?;
        let background = BackgroundClear::new(&f);
        let tile_culling = TileCullingPass::new(&f)?;
        let lighting = LightingPass::new(&f)?;
        let raster = RasterColorPass::new(&f)?;
        let readback = ReadbackPass::new(&f);
        commands.run("frame", |cmd| {
            let mut r = Recorder::new(&self.device, cmd, timestamps);
            r.run(&vertex_lighting);
            r.run(&triangle_lighting);
            r.run(&gbuffer);
            r.run(&background);
            r.run(&tile_culling);
            r.run(&lighting);
            r.run(&raster);
            r.run(&readback);
            r.finish(&readback.host_reads());
        })?;

        let (pixels, gbuffer) = readback.read()?;
        Ok(RenderOutput { width: view.width, height: view.height, pixels, passes: timestamps.read()?, gbuffer })
    }
}
