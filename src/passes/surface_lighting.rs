//! Surface lighting pass (glsl/surface_lighting.comp): the lighting equation per vertex (Gouraud) or
//! per triangle (flat), before rasterisation; one dispatch per mesh. Writes
//! [`COLORS_PER_ELEMENT`] colours per element (front, back side) for the colour raster pass.

use super::plan::FrameInputs;
use super::{method_code, Pass};
use crate::error::Result;
use crate::gpu::features::lighting_constants;
use crate::gpu::interface::{variant_name, COLORS_PER_ELEMENT};
use crate::gpu::reflection::{surface_lighting_comp as b, variant};
use crate::gpu::SurfaceParams;
use crate::options::ShadingMethod;
use crate::scene::MeshRange;
use crate::vulkan::pipeline::Pipeline;
use crate::vulkan::{Access, BufferRange, Device, Use};
use ash::vk;
use std::sync::Arc;

/// Bytes of the colours of `elements` vertices or triangles (one RGBA32F colour per side).
pub fn color_bytes(elements: u64) -> u64 {
    elements * COLORS_PER_ELEMENT as u64 * std::mem::size_of::<[f32; 4]>() as u64
}

pub struct SurfaceLightingPass<'f> {
    f: &'f FrameInputs<'f>,
    /// Gouraud (per vertex) or flat (per triangle).
    method: ShadingMethod,
    meshes: &'f [MeshRange],
    colors: BufferRange<'f>,
    pipeline: Arc<Pipeline>,
    set: vk::DescriptorSet,
}

impl<'f> SurfaceLightingPass<'f> {
    /// The pass for `method` (Gouraud or flat); None when no mesh uses it.
    pub fn new(f: &'f FrameInputs<'f>, method: ShadingMethod) -> Result<Option<Self>> {
        let meshes = f.meshes.ranges(method);
        let colors = match method {
            ShadingMethod::Gouraud => f.buffers.vertex_colors(),
            ShadingMethod::Flat => f.buffers.triangle_colors(),
            ShadingMethod::Phong | ShadingMethod::Forward => return Ok(None),
        };
        if meshes.is_empty() {
            return Ok(None);
        }
        let shader = variant(&variant_name("surface_lighting.comp", &[('m', method_code(method))]))?;
        let constants = lighting_constants(f.options.specular, f.features);
        let name = format!("surface lighting {method:?} {:?} {:?}", f.options.specular, f.features);
        let pipeline = f.pipelines.get(name, |cache, name| Pipeline::compute(f.device, cache, shader, &constants, name))?;
        let set = f
            .descriptors
            .set(&pipeline)
            .storage_buffer(b::VERTICES, &f.scene.vertices)
            .storage_buffer(b::INDICES, &f.scene.indices)
            .storage_buffer(b::MATERIALS, &f.scene.materials)
            .storage_buffer(b::LIGHTS, f.buffers.lights())
            .storage_buffer(b::COLORS, colors)
            .write("surface lighting set")?;
        Ok(Some(SurfaceLightingPass { f, method, meshes, colors, pipeline, set }))
    }
}

impl Pass for SurfaceLightingPass<'_> {
    fn timestamp(&self) -> Option<&'static str> {
        Some(if self.method == ShadingMethod::Gouraud { "vertex lighting" } else { "triangle lighting" })
    }

    fn uses(&self) -> Vec<Use<'_>> {
        let s = self.f.scene;
        vec![
            // The scene's buffers were uploaded by an earlier, completed submission; the lights
            // were written by the host before this one: reads that need no barrier.
            Use::buffer(&s.vertices, Access::ComputeShaderRead),
            Use::buffer(&s.indices, Access::ComputeShaderRead),
            Use::buffer(&s.materials, Access::ComputeShaderRead),
            Use::buffer(self.f.buffers.lights(), Access::ComputeShaderRead),
            Use::buffer(self.colors.buffer, Access::ComputeShaderWrite),
        ]
    }

    fn record(&self, _device: &Device, cmd: vk::CommandBuffer) {
        let c = self.f.constants;
        self.pipeline.bind(cmd, self.set);
        for r in self.meshes {
            let (first, count) = match self.method {
                ShadingMethod::Gouraud => (r.first_vertex, r.vertex_count),
                _ => (r.first_index / 3, r.index_count / 3),
            };
            self.pipeline
                .push(cmd, &SurfaceParams { eye: c.eye, ambient: c.ambient, counts: [count, self.f.light_count(), first, 0] });
            self.pipeline.dispatch(cmd, [count, 1]);
        }
    }
}
