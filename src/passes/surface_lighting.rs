//! Surface lighting pass (glsl/surface_lighting.comp): the lighting equation per vertex (Gouraud) or
//! per triangle (flat), before rasterisation; one dispatch per mesh. Writes
//! [`COLORS_PER_ELEMENT`] colours per element (front, back side) for the colour raster pass.

use super::needs::{self, SurfaceFetch};
use super::plan::FrameInputs;
use super::windows::{self, Batch, Item, Space};
use super::{method_code, Pass};
use crate::error::Result;
use crate::gpu::features::lighting_constants;
use crate::gpu::interface::{variant_name, COLORS_PER_ELEMENT};
use crate::gpu::reflection::{surface_lighting_comp as b, variant};
use crate::gpu::SurfaceParams;
use crate::options::ShadingMethod;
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
    colors: BufferRange<'f>,
    pipeline: Arc<Pipeline>,
    /// One set per storage window (one for the whole scene where it fits the device's
    /// maxStorageBufferRange), with the dispatches that read through it.
    sets: Vec<(vk::DescriptorSet, Batch)>,
}

/// The per-vertex pass's windows: vertices and their colours (and surface vertices), element by element.
const GOURAUD_SPACES: &[Space] = &[windows::VERTICES];
const GOURAUD_SURFACE_SPACES: &[Space] = &[windows::VERTICES_AND_SURFACE];
/// The per-triangle pass's: indices and colours by triangle, and the vertices (and surface vertices)
/// the triangles reference.
const FLAT_SPACES: &[Space] = &[windows::TRIANGLES, Space(&[windows::VERTEX_BYTES])];
const FLAT_SURFACE_SPACES: &[Space] = &[windows::TRIANGLES, Space(&[windows::VERTEX_BYTES, windows::SURFACE_BYTES])];

impl<'f> SurfaceLightingPass<'f> {
    /// The pass for `method` (Gouraud or flat); None when no mesh uses it.
    pub fn new(f: &'f FrameInputs<'f>, method: ShadingMethod) -> Result<Option<Self>> {
        let colors = match method {
            ShadingMethod::Gouraud => f.buffers.vertex_colors(),
            ShadingMethod::Flat => f.buffers.triangle_colors(),
            ShadingMethod::Phong | ShadingMethod::Forward => return Ok(None),
        };
        let meshes: Vec<usize> = f.meshes.indices(method).collect();
        if meshes.is_empty() {
            return Ok(None);
        }
        let (caps, s) = (&f.device.capabilities, f.scene);
        let surface = s.surface.as_ref();
        let fetch = needs::surface_fetch(caps, method, surface.is_some(), s.material_count, f.light_count())?;
        let axes = [('m', method_code(method)), f.material_inputs(), ('f', fetch.code())];
        let shader = variant(&variant_name("surface_lighting.comp", &axes))?;
        let constants = lighting_constants(f.options.specular, f.features);
        let name = format!(
            "surface lighting {method:?} {:?} {:?} {fetch:?}{}",
            f.options.specular,
            f.features,
            f.material_inputs_label()
        );
        let pipeline = f.pipelines.get(name, |cache, name| Pipeline::compute(f.device, cache, shader, &constants, name))?;
        let fits = windows::scene_fits(caps, s.vertex_count as u64, s.index_count as u64 / 3, surface.is_some());
        let (items, spaces) = if method == ShadingMethod::Gouraud {
            // Each mesh's vertices, in runs that fit a window where the scene does not fit whole.
            let vertex_space = windows::vertex_space(surface.is_some());
            let run = if fits { u32::MAX } else { vertex_space.max_span(caps).min(u32::MAX as u64) as u32 };
            let items = meshes
                .iter()
                .flat_map(|&m| {
                    let r = &s.meshes[m];
                    (0..r.vertex_count.div_ceil(run)).map(move |i| {
                        let first = r.first_vertex + i * run;
                        let count = run.min(r.vertex_count - i * run);
                        Item { first, count, spans: [(first, first + count), (0, 0)] }
                    })
                })
                .collect();
            (items, if surface.is_some() { GOURAUD_SURFACE_SPACES } else { GOURAUD_SPACES })
        } else {
            let items = meshes
                .iter()
                .flat_map(|&m| &s.pieces[m])
                .map(|p| {
                    let (first, count) = (p.first_index / 3, p.index_count / 3);
                    Item { first, count, spans: [(first, first + count), p.vertices] }
                })
                .collect();
            (items, if surface.is_some() { FLAT_SURFACE_SPACES } else { FLAT_SPACES })
        };
        let mut sets = Vec::new();
        for batch in windows::batches(items, spaces, caps, fits) {
            let [elements, vertices] = batch.bounds;
            // Gouraud's vertices are its elements; flat's, those its triangles reference.
            let vertex_bound = if method == ShadingMethod::Gouraud { elements } else { vertices };
            let whole = |b: &'f crate::vulkan::Buffer| BufferRange::from(b);
            let mut set = f
                .descriptors
                .set(&pipeline)
                .storage_buffer(b::VERTICES, vertex_bound.range(&s.vertices, windows::VERTEX_BYTES, whole(&s.vertices)))
                .storage_buffer(b::COLORS, elements.range(colors.buffer, windows::COLOR_BYTES, colors));
            if method == ShadingMethod::Flat {
                set =
                    set.storage_buffer(b::INDICES, elements.range(&s.indices, windows::TRIANGLE_INDEX_BYTES, whole(&s.indices)));
            }
            set = match fetch {
                SurfaceFetch::Storage => set.storage_buffer(b::MATERIALS, &s.materials),
                SurfaceFetch::Uniform | SurfaceFetch::UniformMaterials => set.uniform_buffer(b::FEW_MATERIALS, &s.materials),
            };
            set = match fetch {
                SurfaceFetch::Uniform => set.uniform_buffer(b::FEW_LIGHTS, f.buffers.lights()),
                SurfaceFetch::Storage | SurfaceFetch::UniformMaterials => set.storage_buffer(b::LIGHTS, f.buffers.lights()),
            };
            if let Some(inputs) = surface {
                // The same window of vertices as the vertex buffer's.
                let v = &inputs.vertices;
                set = set.storage_buffer(b::SURFACE_VERTICES, vertex_bound.range(v, windows::SURFACE_BYTES, whole(v)));
            }
            let set = set.write("surface lighting set")?;
            sets.push((set, batch));
        }
        Ok(Some(SurfaceLightingPass { f, method, colors, pipeline, sets }))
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
            Use::buffer(&s.materials, Access::ComputeShaderRead),
            Use::buffer(self.f.buffers.lights(), Access::ComputeShaderRead),
            Use::buffer(self.colors.buffer, Access::ComputeShaderWrite),
        ]
        .into_iter()
        // Only the per-triangle variant reads the indices.
        .chain((self.method == ShadingMethod::Flat).then(|| Use::buffer(&s.indices, Access::ComputeShaderRead)))
        .chain(s.surface.as_ref().map(|i| Use::buffer(&i.vertices, Access::ComputeShaderRead)))
        .collect()
    }

    fn record(&self, _device: &Device, cmd: vk::CommandBuffer) {
        let c = self.f.constants;
        for (set, batch) in &self.sets {
            self.pipeline.bind(cmd, *set);
            // Elements count from the window's first; flat's index values from the buffer's start,
            // so the shader subtracts the vertex window's first vertex (0 when bound whole).
            let [elements, vertices] = batch.bounds;
            let first_vertex = if self.method == ShadingMethod::Flat { vertices.base() } else { 0 };
            for item in &batch.items {
                // An item of more workgroups than the device dispatches at once goes in pieces,
                // each with its own first element and count.
                let wx = self.pipeline.workgroup[0];
                for piece in self.pipeline.pieces([item.count, 1]) {
                    let skip = piece.first[0] * wx;
                    let count = (item.count - skip).min(piece.groups[0].saturating_mul(wx));
                    let counts = [count, self.f.light_count(), item.first - elements.base() + skip, first_vertex];
                    self.pipeline.push(cmd, &SurfaceParams { eye: c.eye, ambient: c.ambient, counts });
                    // Each piece is within the limit (Pipeline::pieces): a refusal is a bug.
                    self.pipeline.dispatch(cmd, piece.groups).unwrap_or_else(|e| panic!("{e}"));
                }
            }
        }
    }
}
