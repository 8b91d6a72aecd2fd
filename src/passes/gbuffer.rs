//! G-buffer pass (glsl/gbuffer.vert, glsl/gbuffer.frag): rasterises the Phong meshes, one indexed
//! draw per mesh range, into camera-relative position, normal, material word and reversed-Z depth —
//! for a scene with surface inputs also each pixel's tint and glow (textures and COLOR_0, normal
//! maps applied to the normal, masks cut out), and in frames that read mesh ids back, each pixel's
//! mesh (the draw's first instance).

use super::plan::FrameInputs;
use super::raster::{self, Load, Store, DEPTH_CLEAR, VERTEX_LAYOUT};
use super::Pass;
use crate::error::Result;
use crate::gbuffer_layout::MATERIAL_FORMAT;
use crate::gpu::interface;
use crate::gpu::interface::material_word::NO_GEOMETRY;
use crate::gpu::reflection::{gbuffer_frag as b, gbuffer_vert, variant};
use crate::gpu::GBufferParams;
use crate::options::{GBufferRead, ShadingMethod};
use crate::resources::MATERIAL_INPUT_FORMAT;
use crate::vulkan::pipeline::{Blending, GraphicsTargets, Pipeline};
use crate::vulkan::{Access, Device, Use};
use ash::vk;
use std::sync::Arc;

pub struct GBufferPass<'f> {
    f: &'f FrameInputs<'f>,
    pipeline: Arc<Pipeline>,
    set: vk::DescriptorSet,
    params: GBufferParams,
    /// Writes mesh ids into the targets' mesh image.
    mesh_ids: bool,
}

impl<'f> GBufferPass<'f> {
    /// None when the frame has no deferred half.
    pub fn new(f: &'f FrameInputs<'f>) -> Result<Option<Self>> {
        if f.lighting.is_none() {
            return Ok(None);
        }
        let layout = f.layout;
        let mesh_ids = f.options.read_gbuffer == GBufferRead::SurfacesAndMeshes;
        let ids = ('i', if mesh_ids { interface::mesh_ids::ON } else { interface::mesh_ids::OFF });
        let inputs = f.material_inputs();
        let [p, n] = layout.axes();
        let vs = variant(&interface::variant_name("gbuffer.vert", &[ids, inputs]))?;
        let fs = variant(&interface::variant_name("gbuffer.frag", &[p, n, ids, inputs]))?;
        // The attachments in location order: gbuffer.frag's outputs.
        let mut formats = vec![layout.position_format(), layout.normal_format(), MATERIAL_FORMAT];
        if f.material_targets.is_some() {
            formats.extend([MATERIAL_INPUT_FORMAT; 2]);
        }
        if mesh_ids {
            formats.push(MATERIAL_FORMAT);
        }
        let targets =
            GraphicsTargets { color_formats: &formats, depth_format: f.choices.depth_format, blending: Blending::Opaque };
        let name = format!(
            "gbuffer {layout:?} {:?}{}{}",
            f.choices.depth_format,
            if mesh_ids { " with mesh ids" } else { "" },
            f.material_inputs_label()
        );
        let pipeline = f
            .pipelines
            .get(name, |cache, name| Pipeline::graphics(f.device, cache, vs, fs, &VERTEX_LAYOUT, &targets, &[], name))?;
        let mut set = f.descriptors.set(&pipeline).storage_buffer(b::MATERIALS, &f.scene.materials);
        if let Some(s) = &f.scene.surface {
            set = set
                .storage_buffer(gbuffer_vert::MATERIAL_INPUTS_BUFFER, &s.materials)
                .sampled_images(b::TEXTURES, &s.textures.bindings());
        }
        let set = set.write("gbuffer set")?;
        let c = f.constants;
        Ok(Some(GBufferPass {
            f,
            pipeline,
            set,
            params: GBufferParams { view_proj: c.view_proj, eye: c.eye, forward: c.forward },
            mesh_ids,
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
        if let Some(m) = self.f.material_targets {
            // Pixels without geometry are never read (the material word says so): they need no clear value of meaning.
            colors.extend([color(&m.tint, zero), color(&m.glow, zero)]);
        }
        if let Some(mesh) = t.mesh.as_ref().filter(|_| self.mesh_ids) {
            colors.push(color(mesh, no_geometry));
        }
        // Depth is kept for the colour raster pass when the frame has one (it depth-tests against it).
        let store = if self.f.meshes.rastered() { Store::Keep } else { Store::Discard };
        let depth = raster::attachment(&t.depth, Access::DepthAttachmentReadWrite.info().layout, DEPTH_CLEAR, store);
        raster::begin_rendering(device, cmd, t.extent, &colors, &depth);
        self.pipeline.bind(cmd, self.set);
        self.pipeline.push(cmd, &self.params);
        raster::bind_scene(device, cmd, t.extent, self.f.scene);
        // The first instance is the mesh's index: the mesh-id variant writes it (gl_InstanceIndex).
        for (range, mesh) in self.f.meshes.phong.iter().zip(self.f.meshes.indices(ShadingMethod::Phong)) {
            raster::draw(device, cmd, range, mesh as u32);
        }
        raster::end_rendering(device, cmd);
    }
}
