//! One frame, top to bottom: choose what to draw how, write the lights, record the passes in the
//! order their data flows, submit, wait, read back.

use super::frame_info::{FramePlan, HostPhases};
use super::frame_resources::FrameResources;
use super::Context;
use crate::camera::View;
use crate::error::{Error, Result};
use crate::gbuffer_layout::{texel_bytes, GBufferLayout, MATERIAL_FORMAT};
use crate::gpu::interface::UNIFORM_LIGHTS;
use crate::gpu::lights::{kind_counts, lights_for_view};
use crate::gpu::SceneFeatures;
use crate::options::{GBufferRead, RenderOptions, Shading, ShadingMethod};
use crate::passes::background::BackgroundClear;
use crate::passes::blend_composite::BlendCompositePass;
use crate::passes::gbuffer::{GBufferPass, GBufferSurfacePass};
use crate::passes::lighting::{LightingPass, LightingPlan};
use crate::passes::raster_color::{BlendLayerPass, BlendTarget, RasterColorPass};
use crate::passes::readback::{GBufferReadback, ReadbackPass};
use crate::passes::surface_lighting::{self, SurfaceLightingPass};
use crate::passes::tile_culling::TileCullingPass;
use crate::passes::{FrameConstants, FrameInputs, MeshPlan, Recorder};
use crate::resources::{blend_layer, FrameBufferSizes, FrameTargets, GpuScene, MATERIAL_INPUT_FORMAT};
use crate::scene::Scene;
use crate::vulkan::capabilities::format_bytes;
use crate::vulkan::query::{PassStats, TimingSource};
use std::sync::Arc;
use std::time::Instant;

/// The lit image and what was measured while making it.
pub struct RenderOutput {
    pub width: u32,
    pub height: u32,
    /// Linear RGBA, row-major, top row first.
    pub pixels: Vec<[f32; 4]>,
    /// Time and shader invocations per pass, in recording order (one entry for the whole frame
    /// where the device has no timestamps: see `timing`).
    pub passes: Vec<PassStats>,
    /// Where the times in `passes` come from.
    pub timing: TimingSource,
    /// The G-buffer layout the frame used (the options' unless the device made it fall back).
    pub layout: GBufferLayout,
    pub gbuffer: Option<GBufferReadback>,
    /// The light loop, lit rectangle and methods the frame used.
    pub plan: FramePlan,
    /// Where the host's time went.
    pub host: HostPhases,
}

impl Context {
    /// Renders `scene` (uploaded as `gpu`) through `view`.
    pub fn render(&self, scene: &Scene, gpu: &GpuScene, view: &View, options: &RenderOptions) -> Result<RenderOutput> {
        let mut targets = FrameTargets::new(self, view.width, view.height, options.layout)?;
        if options.read_gbuffer == GBufferRead::SurfacesAndMeshes {
            targets = targets.with_mesh_ids(self)?;
        }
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
        let start = Instant::now();
        // After device loss nothing more is submitted; resources of another context's device
        // cannot be bound here at all.
        self.device.alive()?;
        if !Arc::ptr_eq(gpu.device(), &self.device) || !Arc::ptr_eq(targets.device(), &self.device) {
            let which = if Arc::ptr_eq(gpu.device(), &self.device) { "FrameTargets" } else { "GpuScene" };
            return Err(Error::Internal(format!("render_into: the {which} was made on another context (its own device)")));
        }
        if (targets.extent.width, targets.extent.height) != (view.width, view.height) || targets.requested != options.layout {
            return Err(Error::Options("frame targets do not match the view's size and the options' G-buffer layout".into()));
        }
        if options.read_gbuffer == GBufferRead::SurfacesAndMeshes && targets.mesh.is_none() {
            return Err(Error::Options("reading mesh ids back needs frame targets made with_mesh_ids".into()));
        }
        // A view f32 cannot render as the maths says (vertices far past the image, depths flushed to
        // the far plane) is an error, never a silently wrong image.
        view.check_range(scene)?;
        // What to draw how.
        let methods = match &options.shading {
            Shading::All(method) => vec![*method; gpu.meshes.len()],
            Shading::Auto { tolerance } => crate::auto::choose(scene, &gpu.meshes, view, options.specular, *tolerance)
                .into_iter()
                .map(|c| c.method)
                .collect(),
            Shading::Plan(plan) => plan.clone(),
        };
        // Blending needs the material-input shaders (the alpha); a scene without them has no blend material.
        let blended = |m: &crate::scene::MeshRange| {
            gpu.surface.is_some() && scene.mesh_material(m).is_some_and(|m| m.inputs.alpha_mode == crate::scene::AlphaMode::Blend)
        };
        let blend: Vec<bool> = gpu.meshes.iter().map(blended).collect();
        let meshes = MeshPlan::new(&gpu.meshes, &methods, &blend)?;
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
        // Textured frames write the tint and glow images (with the G-buffer, so only when it is drawn).
        let material_inputs = gpu.surface.is_some() && lighting.is_some();
        if material_inputs {
            frame.material_targets(&self.device, targets.extent)?;
        }
        // A device that cannot blend into the lit image blends into a layer of its own, made for
        // the frames with blended meshes; it lives until the frame's fence (render_into waits).
        let layer = if !meshes.blended.is_empty() && BlendTarget::choose(&self.device.capabilities)? == BlendTarget::Layer {
            Some(blend_layer(&self.device, targets.extent)?)
        } else {
            None
        };
        let FrameResources { commands, descriptors, timestamps, buffers, material_targets } = &mut *frame;
        descriptors.reset()?;
        let texels = view.width as u64 * view.height as u64;
        let (position, normal) = texel_bytes(targets.layout);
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
                gbuffer_readback: {
                    let tint = if material_inputs { texels * format_bytes(MATERIAL_INPUT_FORMAT) } else { 0 };
                    match options.read_gbuffer {
                        GBufferRead::Nothing => None,
                        GBufferRead::Surfaces => Some([texels * position, texels * normal, texels * 4, 0, tint]),
                        GBufferRead::SurfacesAndMeshes => {
                            Some([texels * position, texels * normal, texels * 4, texels * 4, tint])
                        }
                    }
                },
            },
        )?;
        buffers.lights_mut().write(&lights)?;

        let f = FrameInputs {
            device: &self.device,
            pipelines: &self.pipelines,
            descriptors,
            scene: gpu,
            targets,
            layout: targets.layout,
            choices: &self.choices,
            buffers,
            view,
            options,
            meshes: &meshes,
            constants: &constants,
            features,
            light_kinds,
            lighting: lighting.as_ref(),
            material_targets: material_targets.as_ref().filter(|_| material_inputs),
        };
        // The passes, in the order their data flows; a pass the frame does not need is None.
        let vertex_lighting = SurfaceLightingPass::new(&f, ShadingMethod::Gouraud)?;
        let triangle_lighting = SurfaceLightingPass::new(&f, ShadingMethod::Flat)?;
        let gbuffer = GBufferPass::new(&f)?;
        let gbuffer_surface = GBufferSurfacePass::new(&f)?;
        let background = BackgroundClear::new(&f);
        let tile_culling = TileCullingPass::new(&f)?;
        let lighting = LightingPass::new(&f)?;
        let raster = RasterColorPass::new(&f)?;
        let blended = BlendLayerPass::new(&f, layer.as_ref())?;
        let composite = BlendCompositePass::new(&f, layer.as_ref())?;
        let readback = ReadbackPass::new(&f);
        let prepared = Instant::now();
        let recorded = commands.run("frame", |cmd| {
            let mut r = Recorder::new(&self.device, cmd, timestamps);
            r.run(&vertex_lighting);
            r.run(&triangle_lighting);
            r.run(&gbuffer);
            r.run(&gbuffer_surface);
            r.run(&background);
            r.run(&tile_culling);
            r.run(&lighting);
            r.run(&raster);
            r.run(&blended);
            r.run(&composite);
            r.run(&readback);
            r.finish(&readback.host_reads());
            Instant::now()
        })?;
        let waited = Instant::now();

        let (pixels, gbuffer) = readback.read()?;
        let passes = timestamps.read(commands.last_duration())?;
        let timing = timestamps.timing();
        let ms = |from: Instant, to: Instant| (to - from).as_secs_f64() * 1e3;
        let host = HostPhases {
            prepare_ms: ms(start, prepared),
            record_ms: ms(prepared, recorded),
            submit_wait_ms: ms(recorded, waited),
            readback_ms: ms(waited, Instant::now()),
        };
        let l = targets.layout;
        let plan = FramePlan {
            methods: meshes.methods.clone(),
            lighting: f.lighting.cloned(),
            gbuffer_formats: [l.position_format(), l.normal_format(), MATERIAL_FORMAT, self.choices.depth_format],
        };
        Ok(RenderOutput {
            width: view.width,
            height: view.height,
            pixels,
            passes,
            timing,
            layout: targets.layout,
            gbuffer,
            plan,
            host,
        })
    }
}
