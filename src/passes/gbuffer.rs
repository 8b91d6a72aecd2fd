//! G-buffer pass (glsl/gbuffer.vert, glsl/gbuffer.frag): rasterises the Phong meshes, one indexed
//! draw per mesh range, into camera-relative position, normal, material word and reversed-Z depth —
//! for a scene with surface inputs also each pixel's tint and glow (textures and COLOR_0, normal
//! maps applied to the normal, masks cut out), and in frames that read mesh ids back, each pixel's
//! mesh (the draw's first instance).
//!
//! All of that is up to six colour attachments; every device allows a draw four
//! (maxColorAttachments, maxFragmentOutputAttachments, maxFragmentCombinedOutputResources). A
//! device with too few for one draw gets the G-buffer in two ([`GBufferDraws::Two`]): this pass
//! writes position, normal, material word and depth, and [`GBufferSurfacePass`] draws the same
//! meshes again at EQUAL depth for the tint, glow and mesh ids — the same images as one draw, since
//! both compute the same positions (gbuffer.vert's `precise` clip position) and discard the same
//! fragments. Only where two surfaces have exactly the same depth at a pixel can they differ: one
//! draw keeps the first surface drawn there, the second draw's EQUAL the last.

use super::plan::FrameInputs;
use super::raster::{self, Load, MaterialSets, Store, DEPTH_CLEAR, VERTEX_LAYOUT};
use super::Pass;
use crate::error::Error;
use crate::error::Result;
use crate::gbuffer_layout::MATERIAL_FORMAT;
use crate::gpu::interface;
use crate::gpu::interface::gbuffer_outputs;
use crate::gpu::interface::material_word::NO_GEOMETRY;
use crate::gpu::reflection::{gbuffer_frag as b, gbuffer_vert, variant};
use crate::gpu::GBufferParams;
use crate::options::{GBufferRead, ShadingMethod};
use crate::resources::{MaterialTargets, MATERIAL_INPUT_FORMAT};
use crate::vulkan::pipeline::{Blending, GraphicsTargets, Pipeline};
use crate::vulkan::{Access, Capabilities, Device, Image, Use};
use ash::vk;
use std::sync::Arc;

/// How many draws of the Phong meshes write the G-buffer.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GBufferDraws {
    /// One draw writes every attachment.
    One,
    /// The first draw writes position, normal, material word and depth; the second draws the same
    /// meshes at EQUAL depth, writing the tint and glow and the mesh ids.
    Two,
}

impl GBufferDraws {
    /// The fewest draws whose colour attachments the device allows, chosen here only:
    /// maxColorAttachments, maxFragmentOutputAttachments, and maxFragmentCombinedOutputResources
    /// less the Materials storage buffer gbuffer.frag reads (the spec counts written resources only,
    /// the validation layer every one the shader accesses: counted, so that both agree). `surface`:
    /// the frame writes tint and glow; `mesh_ids`: mesh ids.
    pub fn choose(caps: &Capabilities, surface: bool, mesh_ids: bool) -> Result<Self> {
        let l = &caps.limits;
        let combined = l.max_fragment_combined_output_resources.saturating_sub(1);
        let max = l.max_color_attachments.min(l.max_fragment_output_attachments).min(combined);
        let (geometry, rest) = (3, if surface { 2 } else { 0 } + mesh_ids as u32);
        if geometry + rest <= max {
            Ok(GBufferDraws::One)
        } else if geometry <= max && rest <= max {
            Ok(GBufferDraws::Two)
        } else {
            Err(Error::Unsupported(format!(
                "the G-buffer needs {} colour attachments in one draw; {} allows {max} (maxColorAttachments, \
                 maxFragmentOutputAttachments, maxFragmentCombinedOutputResources less one storage buffer)",
                geometry.max(rest),
                caps.name
            )))
        }
    }

    fn of(f: &FrameInputs<'_>) -> Result<Self> {
        let mesh_ids = f.options.read_gbuffer == GBufferRead::SurfacesAndMeshes;
        GBufferDraws::choose(&f.device.capabilities, f.material_targets.is_some(), mesh_ids)
    }
}

pub struct GBufferPass<'f> {
    f: &'f FrameInputs<'f>,
    pipeline: Arc<Pipeline>,
    /// The draws' sets: one per distinct material texture array among the Phong meshes.
    sets: MaterialSets,
    params: GBufferParams,
    /// Writes mesh ids into the targets' mesh image (else [`GBufferSurfacePass`] does, or the frame
    /// has none).
    mesh_ids: bool,
    /// Writes the tint and glow (likewise).
    surface: bool,
    /// [`GBufferSurfacePass`] follows and depth-tests against this pass's depth.
    surface_follows: bool,
}

impl<'f> GBufferPass<'f> {
    /// None when the frame has no deferred half.
    pub fn new(f: &'f FrameInputs<'f>) -> Result<Option<Self>> {
        if f.lighting.is_none() {
            return Ok(None);
        }
        let layout = f.layout;
        let two = GBufferDraws::of(f)? == GBufferDraws::Two;
        let mesh_ids = f.options.read_gbuffer == GBufferRead::SurfacesAndMeshes && !two;
        let ids = ('i', if mesh_ids { interface::mesh_ids::ON } else { interface::mesh_ids::OFF });
        let inputs = f.material_inputs();
        let [p, n] = layout.axes();
        let outputs = ('o', if two { gbuffer_outputs::GEOMETRY } else { gbuffer_outputs::ALL });
        let surface = f.material_targets.is_some() && !two;
        let vs = variant(&interface::variant_name("gbuffer.vert", &[ids, inputs]))?;
        let fs = variant(&interface::variant_name("gbuffer.frag", &[p, n, ids, inputs, outputs]))?;
        // The attachments in location order: gbuffer.frag's outputs.
        let mut formats = vec![layout.position_format(), layout.normal_format(), MATERIAL_FORMAT];
        if surface {
            formats.extend([MATERIAL_INPUT_FORMAT; 2]);
        }
        if mesh_ids {
            formats.push(MATERIAL_FORMAT);
        }
        let targets =
            GraphicsTargets { color_formats: &formats, depth_format: f.choices.depth_format, blending: Blending::Opaque };
        let name = format!(
            "gbuffer {layout:?} {:?}{}{}{}",
            f.choices.depth_format,
            if mesh_ids { " with mesh ids" } else { "" },
            f.material_inputs_label(),
            if two { ", first of two draws" } else { "" }
        );
        let pipeline = f
            .pipelines
            .get(name, |cache, name| Pipeline::graphics(f.device, cache, vs, fs, &VERTEX_LAYOUT, &targets, &[], name))?;
        let sets = phong_sets(f, &pipeline, "gbuffer set")?;
        let c = f.constants;
        Ok(Some(GBufferPass {
            f,
            pipeline,
            sets,
            params: GBufferParams { view_proj: c.view_proj, eye: c.eye, forward: c.forward },
            mesh_ids,
            surface,
            surface_follows: two,
        }))
    }
}

impl Pass for GBufferPass<'_> {
    fn timestamp(&self) -> Option<&'static str> {
        Some("gbuffer")
    }

    fn uses(&self) -> Vec<Use<'_>> {
        let t = self.f.targets;
        let mesh = t.mesh.as_ref().filter(|_| self.mesh_ids);
        let mut uses = vec![
            // Cleared, then written: the previous contents do not matter (UNDEFINED is fine).
            Use::image(&t.position, Access::ColorAttachmentWrite),
            Use::image(&t.normal, Access::ColorAttachmentWrite),
            Use::image(&t.material, Access::ColorAttachmentWrite),
            Use::image(&t.depth, Access::DepthAttachmentReadWrite),
            // The fragment shader reads each fragment's material (two-sidedness).
            Use::buffer(&self.f.scene.materials, Access::FragmentShaderReadStorage),
        ];
        if let Some(m) = self.f.material_targets {
            uses.extend([Use::image(&m.tint, Access::ColorAttachmentWrite), Use::image(&m.glow, Access::ColorAttachmentWrite)]);
        }
        // The textures are not listed: their upload left them in the layout sampling reads (resources/textures.rs).
        if let Some(s) = &self.f.scene.surface {
            uses.extend([
                Use::buffer(&s.vertices, Access::VertexInput),
                // MaterialInputs: read per vertex (pass_material_inputs in gbuffer.vert), never per fragment.
                Use::buffer(&s.materials, Access::VertexShaderReadStorage),
            ]);
        }
        uses.extend(mesh.map(|image| Use::image(image, Access::ColorAttachmentWrite)));
        uses
    }

    fn record(&self, device: &Device, cmd: vk::CommandBuffer) {
        let t = self.f.targets;
        let zero = Load::Clear(vk::ClearValue { color: vk::ClearColorValue { float32: [0.0; 4] } });
        // The material word's clear value marks "no geometry": the lighting pass writes the background there.
        let no_geometry = Load::Clear(vk::ClearValue { color: vk::ClearColorValue { uint32: [NO_GEOMETRY; 4] } });
        let color = |image, load| raster::attachment(image, vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL, load, Store::Keep);
        let mut colors = vec![color(&t.position, zero), color(&t.normal, zero), color(&t.material, no_geometry)];
        if let Some(m) = self.f.material_targets.filter(|_| self.surface) {
            colors.extend(surface_attachments(m));
        }
        if let Some(mesh) = t.mesh.as_ref().filter(|_| self.mesh_ids) {
            colors.push(mesh_attachment(mesh));
        }
        // Depth is kept for the passes that depth-test against it: the G-buffer's second draw and
        // the colour raster pass, when the frame has them.
        let store = if self.surface_follows || self.f.meshes.rastered() { Store::Keep } else { Store::Discard };
        let depth = raster::attachment(&t.depth, Access::DepthAttachmentReadWrite.info().layout, DEPTH_CLEAR, store);
        raster::begin_rendering(device, cmd, t.extent, &colors, &depth);
        self.pipeline.bind(cmd, self.sets.first());
        self.pipeline.push(cmd, &self.params);
        draw_phong(self.f, device, cmd, &self.pipeline, &self.sets);
        raster::end_rendering(device, cmd);
    }
}

/// The tint and glow attachments, cleared. Pixels without geometry are never read (the material
/// word says so): they need no clear value of meaning.
fn surface_attachments(m: &MaterialTargets) -> [vk::RenderingAttachmentInfo<'static>; 2] {
    let zero = Load::Clear(vk::ClearValue { color: vk::ClearColorValue { float32: [0.0; 4] } });
    let color = |image, load| raster::attachment(image, vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL, load, Store::Keep);
    [color(&m.tint, zero), color(&m.glow, zero)]
}

/// The mesh id attachment, cleared to NO_GEOMETRY (like the material word: no mesh there).
fn mesh_attachment(image: &Image) -> vk::RenderingAttachmentInfo<'static> {
    let no_geometry = Load::Clear(vk::ClearValue { color: vk::ClearColorValue { uint32: [NO_GEOMETRY; 4] } });
    raster::attachment(image, vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL, no_geometry, Store::Keep)
}

/// The G-buffer sets of `pipeline` (either draw's), one per material texture array among the
/// Phong meshes ([`MaterialSets`]), in [`draw_phong`]'s order.
fn phong_sets(f: &FrameInputs<'_>, pipeline: &Pipeline, name: &str) -> Result<MaterialSets> {
    let meshes: Vec<usize> = f.meshes.indices(ShadingMethod::Phong).collect();
    MaterialSets::new(f.scene, &meshes, |textures| {
        let set = f.descriptors.set(pipeline).storage_buffer(b::MATERIALS, &f.scene.materials);
        match (&f.scene.surface, textures) {
            (Some(s), Some(textures)) => set
                .storage_buffer(gbuffer_vert::MATERIAL_INPUTS_BUFFER, &s.materials)
                .sampled_images(b::MATERIAL_TEXTURES, &textures),
            _ => set,
        }
        .write(name)
    })
}

/// Binds the scene and draws the Phong meshes, one draw per mesh, in the frame's order, each with
/// its set of `sets` (`pipeline` bound with the first). The first instance is the mesh's index:
/// the mesh-id variant writes it (gl_InstanceIndex).
fn draw_phong(f: &FrameInputs<'_>, device: &Device, cmd: vk::CommandBuffer, pipeline: &Pipeline, sets: &MaterialSets) {
    raster::bind_scene(device, cmd, f.targets.extent, f.scene);
    let mut bound = sets.first();
    for (draw, (range, mesh)) in f.meshes.phong.iter().zip(f.meshes.indices(ShadingMethod::Phong)).enumerate() {
        sets.bind_for(device, cmd, pipeline, draw, &mut bound);
        raster::draw(device, cmd, range, mesh as u32);
    }
}

/// The G-buffer's second draw ([`GBufferDraws::Two`]): the Phong meshes again, depth-tested EQUAL
/// against the first draw's depth and not writing it, so that exactly the fragments the first kept
/// write their tint and glow and their mesh ids.
pub struct GBufferSurfacePass<'f> {
    f: &'f FrameInputs<'f>,
    /// The tint and glow images, in frames with material inputs.
    targets: Option<&'f MaterialTargets>,
    /// The mesh id image, in frames that read mesh ids back.
    mesh: Option<&'f Image>,
    pipeline: Arc<Pipeline>,
    /// The draws' sets: one per distinct material texture array among the Phong meshes.
    sets: MaterialSets,
    params: GBufferParams,
}

impl<'f> GBufferSurfacePass<'f> {
    /// None unless the frame's G-buffer is drawn in two.
    pub fn new(f: &'f FrameInputs<'f>) -> Result<Option<Self>> {
        if f.lighting.is_none() || GBufferDraws::of(f)? != GBufferDraws::Two {
            return Ok(None);
        }
        let targets = f.material_targets;
        let mesh = f.targets.mesh.as_ref().filter(|_| f.options.read_gbuffer == GBufferRead::SurfacesAndMeshes);
        let ids = ('i', if mesh.is_some() { interface::mesh_ids::ON } else { interface::mesh_ids::OFF });
        let inputs = f.material_inputs();
        let vs = variant(&interface::variant_name("gbuffer.vert", &[ids, inputs]))?;
        let fs = variant(&interface::variant_name("gbuffer.frag", &[ids, inputs, ('o', gbuffer_outputs::SURFACE)]))?;
        // The attachments in location order: gbuffer.frag's outputs.
        let mut formats = Vec::new();
        if targets.is_some() {
            formats.extend([MATERIAL_INPUT_FORMAT; 2]);
        }
        if mesh.is_some() {
            formats.push(MATERIAL_FORMAT);
        }
        let targets_info = GraphicsTargets {
            color_formats: &formats,
            depth_format: f.choices.depth_format,
            blending: Blending::OpaqueAtEqualDepth,
        };
        let name = format!(
            "gbuffer {:?}{}{}, second of two draws",
            f.choices.depth_format,
            if mesh.is_some() { " with mesh ids" } else { "" },
            f.material_inputs_label()
        );
        let pipeline = f
            .pipelines
            .get(name, |cache, name| Pipeline::graphics(f.device, cache, vs, fs, &VERTEX_LAYOUT, &targets_info, &[], name))?;
        let sets = phong_sets(f, &pipeline, "gbuffer second draw set")?;
        let c = f.constants;
        let params = GBufferParams { view_proj: c.view_proj, eye: c.eye, forward: c.forward };
        Ok(Some(GBufferSurfacePass { f, targets, mesh, pipeline, sets, params }))
    }
}

impl Pass for GBufferSurfacePass<'_> {
    fn timestamp(&self) -> Option<&'static str> {
        None
    }

    fn uses(&self) -> Vec<Use<'_>> {
        let f = self.f;
        let mut uses = vec![
            // Tested against the first draw's depth (not written: the pipeline tests EQUAL only).
            Use::image(&f.targets.depth, Access::DepthAttachmentReadWrite),
            // Two-sidedness, in the fragment shader.
            Use::buffer(&f.scene.materials, Access::FragmentShaderReadStorage),
        ];
        if let Some(m) = self.targets {
            uses.extend([Use::image(&m.tint, Access::ColorAttachmentWrite), Use::image(&m.glow, Access::ColorAttachmentWrite)]);
        }
        uses.extend(self.mesh.map(|image| Use::image(image, Access::ColorAttachmentWrite)));
        if let Some(s) = &f.scene.surface {
            // The material inputs are read per vertex (gbuffer.vert).
            uses.extend([
                Use::buffer(&s.vertices, Access::VertexInput),
                Use::buffer(&s.materials, Access::VertexShaderReadStorage),
            ]);
        }
        uses
    }

    fn record(&self, device: &Device, cmd: vk::CommandBuffer) {
        let t = self.f.targets;
        let mut colors = Vec::new();
        if let Some(m) = self.targets {
            colors.extend(surface_attachments(m));
        }
        if let Some(mesh) = self.mesh {
            colors.push(mesh_attachment(mesh));
        }
        let store = if self.f.meshes.rastered() { Store::Keep } else { Store::Discard };
        let depth = raster::attachment(&t.depth, Access::DepthAttachmentReadWrite.info().layout, Load::Keep, store);
        raster::begin_rendering(device, cmd, t.extent, &colors, &depth);
        self.pipeline.bind(cmd, self.sets.first());
        self.pipeline.push(cmd, &self.params);
        draw_phong(self.f, device, cmd, &self.pipeline, &self.sets);
        raster::end_rendering(device, cmd);
    }
}
