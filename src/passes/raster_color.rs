//! Colour raster pass (glsl/raster_color.vert/.frag): draws the flat, Gouraud and forward meshes
//! straight into the lit image — flat with per-triangle colours, Gouraud with interpolated vertex
//! colours, forward with per-fragment lighting — depth-tested against the G-buffer pass's depth, so
//! that both halves of a mixed plan composite correctly — and last, the alpha-blended meshes,
//! forward, back to front, over everything opaque. One rendering instance, one pipeline per method.
//!
//! A device that cannot blend into the lit image's format (COLOR_ATTACHMENT_BLEND is not mandatory
//! for RGBA32F) gets the blended meshes from [`BlendLayerPass`] instead: blended into a layer of a
//! format every device blends (RGBA16F), which the blend composite pass lays over the lit image.

use super::needs;
use super::plan::FrameInputs;
use super::raster::{self, Load, MaterialSets, Store, DEPTH_CLEAR, VERTEX_LAYOUT};
use super::windows::{self, Batch, Item, Piece, Space};
use super::{method_code, Pass};
use crate::error::Result;
use crate::gpu::features::lighting_constants;
use crate::gpu::interface::variant_name;
use crate::gpu::reflection::spec;
use crate::gpu::reflection::{raster_color_frag as b, raster_color_vert, variant};
use crate::gpu::RasterParams;
use crate::options::ShadingMethod;
use crate::resources::{BLEND_LAYER_FORMAT, OUTPUT_FORMAT};
use crate::vulkan::pipeline::{Blending, GraphicsTargets, Pipeline};
use crate::vulkan::{Access, BufferRange, Capabilities, Device, FormatUse, Image, Need, Use};
use ash::vk;
use std::sync::Arc;

/// One method's draws.
struct Draws<'f> {
    method: ShadingMethod,
    /// Flat: the triangle colours; Gouraud: the vertex colours; forward: none (the lights buffer
    /// fills the binding, which its shaders do not read).
    colors: BufferRange<'f>,
    pipeline: Arc<Pipeline>,
    /// The sets of each window of the colours (passes/windows.rs; one window where they fit
    /// whole): one per distinct material texture array among its draws (index ranges), which
    /// read through the window.
    sets: Vec<(MaterialSets, Batch)>,
}

/// The colours a draw reads: flat's by triangle, Gouraud's by vertex.
const COLOR_SPACE: &[Space] = &[Space(&[windows::COLOR_BYTES])];

/// Where the alpha-blended meshes are blended: chosen from the lit image's format features, here only.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BlendTarget {
    /// Into the lit image, by the colour raster pass (its format blends on this device).
    LitImage,
    /// Into a layer image of [`BLEND_LAYER_FORMAT`] ([`BlendLayerPass`]), composited over the lit
    /// image afterwards (src/passes/blend_composite.rs): the lit image's format cannot blend
    /// (VUID-VkGraphicsPipelineCreateInfo-renderPass-06062). Each layer's colour is rounded to f16
    /// there, so blended pixels may differ from the lit-image blend by a few parts in 2^11.
    Layer,
}

impl BlendTarget {
    /// The lit image where its format blends; else the layer, where RGBA16F blends and is a
    /// storage image (both mandatory), else an error naming the missing format use.
    pub fn choose(caps: &Capabilities) -> Result<Self> {
        const BLEND: &[FormatUse] = &[FormatUse::ColorAttachment, FormatUse::BlendedColorAttachment];
        if caps.has(&Need::Format(OUTPUT_FORMAT, BLEND)) {
            return Ok(BlendTarget::LitImage);
        }
        const LAYER: &[FormatUse] = &[FormatUse::ColorAttachment, FormatUse::BlendedColorAttachment, FormatUse::StorageImage];
        caps.require(
            "alpha blending (into a layer, the lit image's format cannot blend)",
            &[Need::Format(BLEND_LAYER_FORMAT, LAYER)],
        )?;
        Ok(BlendTarget::Layer)
    }
}

pub struct RasterColorPass<'f> {
    f: &'f FrameInputs<'f>,
    draws: Vec<Draws<'f>>,
    /// The deferred half has drawn first: load the lit image and depth instead of clearing them.
    over_deferred: bool,
    /// The blend layer pass draws after this one and depth-tests against its depth.
    layer_follows: bool,
}

impl<'f> RasterColorPass<'f> {
    /// None when no mesh is flat, Gouraud or forward (or blended, where the lit image blends).
    pub fn new(f: &'f FrameInputs<'f>) -> Result<Option<Self>> {
        if !f.meshes.rastered() {
            return Ok(None);
        }
        let blended = !f.meshes.blended.is_empty();
        let layer_follows = blended && BlendTarget::choose(&f.device.capabilities)? == BlendTarget::Layer;
        let mut draws = Vec::new();
        let opaque = |method| f.meshes.indices(method).collect();
        let methods: [(ShadingMethod, BufferRange<'f>, Vec<usize>); 3] = [
            (ShadingMethod::Flat, f.buffers.triangle_colors(), opaque(ShadingMethod::Flat)),
            (ShadingMethod::Gouraud, f.buffers.vertex_colors(), opaque(ShadingMethod::Gouraud)),
            (ShadingMethod::Forward, f.buffers.lights().into(), opaque(ShadingMethod::Forward)),
        ];
        for (method, colors, meshes) in methods {
            if !meshes.is_empty() {
                draws.push(method_draws(f, method, colors, &meshes, OUTPUT_FORMAT, Blending::Opaque)?);
            }
        }
        // The blended meshes last, so that everything opaque is in the image they blend over.
        if blended && !layer_follows {
            draws.push(method_draws(
                f,
                ShadingMethod::Forward,
                f.buffers.lights().into(),
                &back_to_front(f),
                OUTPUT_FORMAT,
                Blending::Over,
            )?);
        }
        // Without draws the pass still runs where the deferred half does not: its rendering
        // instance clears the lit image and depth for the blend layer pass.
        if draws.is_empty() && f.lighting.is_some() {
            return Ok(None);
        }
        Ok(Some(RasterColorPass { f, draws, over_deferred: f.lighting.is_some(), layer_follows }))
    }
}

/// One method's pipeline (drawing into `format` with `blending`) and descriptor sets for `meshes`.
fn method_draws<'f>(
    f: &'f FrameInputs<'f>,
    method: ShadingMethod,
    colors: BufferRange<'f>,
    meshes: &[usize],
    format: vk::Format,
    blending: Blending,
) -> Result<Draws<'f>> {
    let (caps, s) = (&f.device.capabilities, f.scene);
    let fits = windows::scene_fits(caps, s.vertex_count as u64, s.index_count as u64 / 3, s.surface.is_some());
    if method == ShadingMethod::Flat {
        caps.require("flat shading", needs::FLAT_SHADING)?;
    }
    let code = method_code(method);
    let inputs = f.material_inputs();
    let (vs, fs) = (
        variant(&variant_name("raster_color.vert", &[('m', code), inputs]))?,
        variant(&variant_name("raster_color.frag", &[('m', code), inputs]))?,
    );
    let targets = GraphicsTargets { color_formats: &[format], depth_format: f.choices.depth_format, blending };
    let mut constants = lighting_constants(f.options.specular, f.features);
    constants.push((spec::BLENDED, matches!(blending, Blending::Over | Blending::OverLayer) as u32));
    let name = format!(
        "raster colour {method:?} {blending:?} {:?} {:?} {:?}{}",
        f.options.specular,
        f.features,
        f.choices.depth_format,
        f.material_inputs_label()
    );
    let pipeline = f
        .pipelines
        .get(name, |cache, name| Pipeline::graphics(f.device, cache, vs, fs, &VERTEX_LAYOUT, &targets, &constants, name))?;
    // Each piece's index range, and the colours it reads: its triangles (flat) or the
    // vertices its indices reference (Gouraud). Forward reads no colours.
    let pieces: Vec<(usize, &Piece)> = meshes.iter().flat_map(|&m| s.pieces[m].iter().map(move |p| (m, p))).collect();
    let items = pieces
        .iter()
        .map(|&(_, p)| {
            let triangles = (p.first_index / 3, (p.first_index + p.index_count) / 3);
            let span = if method == ShadingMethod::Gouraud { p.vertices } else { triangles };
            Item { first: p.first_index, count: p.index_count, spans: [span, (0, 0)] }
        })
        .collect();
    // Batches keep the items' order: each batch's draws are the next pieces.
    let mut piece_meshes = pieces.iter().map(|&(m, _)| m);
    let mut sets = Vec::new();
    for batch in windows::batches(items, COLOR_SPACE, caps, fits || method == ShadingMethod::Forward) {
        let draw_meshes: Vec<usize> = piece_meshes.by_ref().take(batch.items.len()).collect();
        let batch_sets = MaterialSets::new(s, &draw_meshes, |textures| {
            let set = f
                .descriptors
                .set(&pipeline)
                .storage_buffer(b::COLORS, batch.bounds[0].range(colors.buffer, windows::COLOR_BYTES, colors))
                .storage_buffer(b::MATERIALS, &s.materials)
                .storage_buffer(b::LIGHTS, f.buffers.lights());
            match (&s.surface, textures) {
                (Some(i), Some(textures)) => set
                    .storage_buffer(raster_color_vert::MATERIAL_INPUTS_BUFFER, &i.materials)
                    .sampled_images(b::MATERIAL_TEXTURES, &textures),
                _ => set,
            }
            .write("raster colour set")
        })?;
        sets.push((batch_sets, batch));
    }
    Ok(Draws { method, colors, pipeline, sets })
}

/// Records `draws` inside a rendering instance, the scene bound.
fn record_draws(f: &FrameInputs<'_>, device: &Device, cmd: vk::CommandBuffer, draws: &[Draws<'_>]) {
    let c = f.constants;
    let params = RasterParams { view_proj: c.view_proj, eye: c.eye, ambient: c.ambient, counts: [0, f.light_count(), 0, 0] };
    for d in draws {
        for (sets, batch) in &d.sets {
            let mut bound = sets.first();
            d.pipeline.bind(cmd, bound);
            let base = batch.bounds[0].base();
            // Gouraud reads its vertices' colours at gl_VertexIndex: a window from vertex `base`
            // is read with the vertex buffer bound from `base` too and the draw's vertex offset
            // −base, so that vertex fetch and colour index both count from the window.
            let vertex_offset = if d.method == ShadingMethod::Gouraud && base > 0 {
                raster::bind_vertices_from(device, cmd, f.scene, base);
                -(base as i32)
            } else {
                0
            };
            for (draw, item) in batch.items.iter().enumerate() {
                sets.bind_for(device, cmd, &d.pipeline, draw, &mut bound);
                // Flat reads its triangle's colour at (the draw's first triangle + gl_PrimitiveID),
                // counted from the window.
                let first_triangle = if d.method == ShadingMethod::Flat { item.first / 3 - base } else { 0 };
                d.pipeline.push(cmd, &RasterParams { counts: [0, params.counts[1], first_triangle, 0], ..params });
                raster::draw_indexed(device, cmd, item.first, item.count, vertex_offset, 0);
            }
            if vertex_offset != 0 {
                raster::bind_vertices_from(device, cmd, f.scene, 0);
            }
        }
    }
}

impl Pass for RasterColorPass<'_> {
    fn timestamp(&self) -> Option<&'static str> {
        Some("raster")
    }

    fn uses(&self) -> Vec<Use<'_>> {
        let t = self.f.targets;
        // Over the deferred half, the lit image is loaded (a read of what the lighting pass wrote)
        // and the depth test reads the G-buffer pass's depth.
        let output = if self.over_deferred { Access::ColorAttachmentReadWrite } else { Access::ColorAttachmentWrite };
        let mut uses = vec![Use::image(&t.output, output), Use::image(&t.depth, Access::DepthAttachmentReadWrite)];
        // The surface lighting pass's colours must be visible to the vertex (Gouraud) and fragment
        // (flat) shaders; materials and lights are read by both stages.
        uses.extend(self.draws.iter().map(|d| Use::buffer(d.colors.buffer, Access::GraphicsShaderReadStorage)));
        uses.push(Use::buffer(&self.f.scene.materials, Access::GraphicsShaderReadStorage));
        uses.push(Use::buffer(self.f.buffers.lights(), Access::GraphicsShaderReadStorage));
        if let Some(s) = &self.f.scene.surface {
            // MaterialInputs: read per vertex (pass_material_inputs in raster_color.vert) only.
            uses.push(Use::buffer(&s.materials, Access::VertexShaderReadStorage));
        }
        uses
    }

    fn record(&self, device: &Device, cmd: vk::CommandBuffer) {
        let (t, c) = (self.f.targets, self.f.constants);
        let (color_load, depth_load) = if self.over_deferred {
            (Load::Keep, Load::Keep)
        } else {
            (Load::Clear(vk::ClearValue { color: vk::ClearColorValue { float32: c.background } }), DEPTH_CLEAR)
        };
        let color = [raster::attachment(&t.output, Access::ColorAttachmentWrite.info().layout, color_load, Store::Keep)];
        let depth_store = if self.layer_follows { Store::Keep } else { Store::Discard };
        let depth = raster::attachment(&t.depth, Access::DepthAttachmentReadWrite.info().layout, depth_load, depth_store);
        raster::begin_rendering(device, cmd, t.extent, &color, &depth);
        raster::bind_scene(device, cmd, t.extent, self.f.scene);
        record_draws(self.f, device, cmd, &self.draws);
        raster::end_rendering(device, cmd);
    }
}

/// The alpha-blended meshes on a device whose lit image format cannot blend ([`BlendTarget::Layer`]):
/// forward, back to front, blended into the layer image ([`Blending::OverLayer`]), depth-tested
/// against everything opaque. The blend composite pass then lays the layer over the lit image.
pub struct BlendLayerPass<'f> {
    f: &'f FrameInputs<'f>,
    layer: &'f Image,
    draws: Vec<Draws<'f>>,
}

impl<'f> BlendLayerPass<'f> {
    /// None without a layer (no blended meshes, or the lit image blends them itself).
    pub fn new(f: &'f FrameInputs<'f>, layer: Option<&'f Image>) -> Result<Option<Self>> {
        let Some(layer) = layer else { return Ok(None) };
        let draws = vec![method_draws(
            f,
            ShadingMethod::Forward,
            f.buffers.lights().into(),
            &back_to_front(f),
            BLEND_LAYER_FORMAT,
            Blending::OverLayer,
        )?];
        Ok(Some(BlendLayerPass { f, layer, draws }))
    }
}

impl Pass for BlendLayerPass<'_> {
    fn timestamp(&self) -> Option<&'static str> {
        None
    }

    fn uses(&self) -> Vec<Use<'_>> {
        let f = self.f;
        // Cleared, then blended into; depth tested against what the opaque passes wrote (read only:
        // the blended pipelines write no depth).
        let mut uses = vec![
            Use::image(self.layer, Access::ColorAttachmentWrite),
            Use::image(&f.targets.depth, Access::DepthAttachmentReadWrite),
            Use::buffer(&f.scene.materials, Access::GraphicsShaderReadStorage),
            Use::buffer(f.buffers.lights(), Access::GraphicsShaderReadStorage),
        ];
        if let Some(s) = &f.scene.surface {
            // MaterialInputs: read per vertex (pass_material_inputs in raster_color.vert) only.
            uses.push(Use::buffer(&s.materials, Access::VertexShaderReadStorage));
        }
        uses
    }

    fn record(&self, device: &Device, cmd: vk::CommandBuffer) {
        let t = self.f.targets;
        // Nothing over the image yet: no colour, everything shows through.
        let clear = Load::Clear(vk::ClearValue { color: vk::ClearColorValue { float32: [0.0, 0.0, 0.0, 1.0] } });
        let color = [raster::attachment(self.layer, Access::ColorAttachmentWrite.info().layout, clear, Store::Keep)];
        let depth = raster::attachment(&t.depth, Access::DepthAttachmentReadWrite.info().layout, Load::Keep, Store::Discard);
        raster::begin_rendering(device, cmd, t.extent, &color, &depth);
        raster::bind_scene(device, cmd, t.extent, self.f.scene);
        record_draws(self.f, device, cmd, &self.draws);
        raster::end_rendering(device, cmd);
    }
}

/// The blended meshes, farthest first (by the centre of each mesh's bounds): "over" is drawn back to
/// front. Per mesh, not per triangle: the triangles of one mesh, and meshes that interleave in depth,
/// keep their own order.
fn back_to_front(f: &FrameInputs<'_>) -> Vec<usize> {
    let eye = f.view.eye();
    let distance = |i: usize| f.scene.bounds[i].map_or(0.0, |(lo, hi)| ((lo + hi) * 0.5 - eye).length());
    let mut meshes: Vec<usize> = f.meshes.blended_indices().collect();
    meshes.sort_by(|&a, &b| distance(b).total_cmp(&distance(a)));
    meshes
}
