//! What the two raster passes (G-buffer, colour raster) share: the scene's vertex layout, the depth
//! attachment's convention, attachment load/store choices, binding and drawing the scene, and each
//! draw's descriptor set with its material's textures.

use crate::error::Result;
use crate::gpu::interface::{MATERIAL_TEXTURES, NO_TEXTURE};
use crate::resources::GpuScene;
use crate::scene::{MeshRange, SurfaceVertex, Vertex};
use crate::vulkan::pipeline::{Pipeline, VertexLayout};
use crate::vulkan::{Device, Image, Sampler};
use ash::vk;
use std::mem::{offset_of, size_of};

/// `Vertex` as the vertex input reads it, binding 0, and `SurfaceVertex`, binding 1 (textured or
/// vertex-coloured scenes only). A shader's input `in_NAME` reads the attribute `NAME`; a pass whose
/// shader lights before rasterising declares no `in_normal`, so the normal is not fetched (an
/// unread attribute also draws a validation warning), and an untextured shader no surface input.
pub const VERTEX_LAYOUT: VertexLayout = VertexLayout {
    buffers: &[
        (
            size_of::<Vertex>() as u32,
            &[
                ("position", offset_of!(Vertex, position) as u32, vk::Format::R32G32B32_SFLOAT),
                ("normal", offset_of!(Vertex, normal) as u32, vk::Format::R32G32B32_SFLOAT),
                ("material", offset_of!(Vertex, material) as u32, vk::Format::R32_UINT),
            ],
        ),
        (
            size_of::<SurfaceVertex>() as u32,
            &[
                ("uv0", offset_of!(SurfaceVertex, uv) as u32, vk::Format::R32G32_SFLOAT),
                ("uv1", offset_of!(SurfaceVertex, uv) as u32 + 8, vk::Format::R32G32_SFLOAT),
                ("color", offset_of!(SurfaceVertex, color) as u32, vk::Format::R32G32B32A32_SFLOAT),
                ("tangent", offset_of!(SurfaceVertex, tangent) as u32, vk::Format::R32G32B32A32_SFLOAT),
            ],
        ),
    ],
};

/// What an attachment holds when a rendering instance begins.
#[derive(Clone, Copy)]
pub enum Load {
    /// Cleared to this value.
    Clear(vk::ClearValue),
    /// What an earlier pass wrote (LOAD_OP_LOAD: a read of the attachment).
    Keep,
}

/// Whether an attachment's contents matter after the rendering instance.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Store {
    /// A later pass reads them.
    Keep,
    /// Nothing reads them again.
    Discard,
}

/// An attachment of a rendering instance, in `layout`.
pub fn attachment(image: &Image, layout: vk::ImageLayout, load: Load, store: Store) -> vk::RenderingAttachmentInfo<'static> {
    let info = vk::RenderingAttachmentInfo::default().image_view(image.view).image_layout(layout).store_op(match store {
        Store::Keep => vk::AttachmentStoreOp::STORE,
        Store::Discard => vk::AttachmentStoreOp::DONT_CARE,
    });
    match load {
        Load::Clear(value) => info.load_op(vk::AttachmentLoadOp::CLEAR).clear_value(value),
        Load::Keep => info.load_op(vk::AttachmentLoadOp::LOAD),
    }
}

/// Reversed-Z depth is cleared to 0 (infinitely far); the pipelines keep fragments with GREATER depth.
pub const DEPTH_CLEAR: Load =
    Load::Clear(vk::ClearValue { depth_stencil: vk::ClearDepthStencilValue { depth: 0.0, stencil: 0 } });

/// Begins a rendering instance over the whole of `extent`.
pub fn begin_rendering(
    device: &Device,
    cmd: vk::CommandBuffer,
    extent: vk::Extent2D,
    colors: &[vk::RenderingAttachmentInfo],
    depth: &vk::RenderingAttachmentInfo,
) {
    let area = vk::Rect2D { offset: vk::Offset2D::default(), extent };
    let rendering =
        vk::RenderingInfo::default().render_area(area).layer_count(1).color_attachments(colors).depth_attachment(depth);
    // SAFETY: `cmd` is recording outside a rendering instance; the attachments' images are in the
    // layouts named in their infos (the recorder's barriers put them there).
    unsafe { device.raw.cmd_begin_rendering(cmd, &rendering) };
}

pub fn end_rendering(device: &Device, cmd: vk::CommandBuffer) {
    // SAFETY: closes the rendering instance begun by `begin_rendering`.
    unsafe { device.raw.cmd_end_rendering(cmd) };
}

/// Sets viewport and scissor to the whole image and binds the scene's vertex buffers (the surface
/// inputs too, where the scene has them) and index buffer.
pub fn bind_scene(device: &Device, cmd: vk::CommandBuffer, extent: vk::Extent2D, scene: &GpuScene) {
    let area = vk::Rect2D { offset: vk::Offset2D::default(), extent };
    let viewport =
        vk::Viewport { x: 0.0, y: 0.0, width: extent.width as f32, height: extent.height as f32, min_depth: 0.0, max_depth: 1.0 };
    // SAFETY: `cmd` is recording; the buffers live until the frame's fence signals.
    unsafe {
        device.raw.cmd_set_viewport(cmd, 0, &[viewport]);
        device.raw.cmd_set_scissor(cmd, 0, &[area]);
        device.raw.cmd_bind_index_buffer(cmd, scene.indices.raw, 0, vk::IndexType::UINT32);
    }
    bind_vertices_from(device, cmd, scene, 0);
}

/// Binds the scene's vertex buffers from vertex `first` (a draw then counts its vertices from there).
pub fn bind_vertices_from(device: &Device, cmd: vk::CommandBuffer, scene: &GpuScene, first: u32) {
    let [(vertex, _), (surface, _)] = [VERTEX_LAYOUT.buffers[0], VERTEX_LAYOUT.buffers[1]];
    // SAFETY: `cmd` is recording; the buffers live until the frame's fence signals and hold the vertex.
    unsafe {
        device.raw.cmd_bind_vertex_buffers(cmd, 0, &[scene.vertices.raw], &[first as u64 * vertex as u64]);
        if let Some(inputs) = &scene.surface {
            device.raw.cmd_bind_vertex_buffers(cmd, 1, &[inputs.vertices.raw], &[first as u64 * surface as u64]);
        }
    }
}

/// One indexed draw of a mesh range, as instance `first_instance` (the mesh-id G-buffer variant
/// writes it).
pub fn draw(device: &Device, cmd: vk::CommandBuffer, range: &MeshRange, first_instance: u32) {
    draw_indexed(device, cmd, range.first_index, range.index_count, 0, first_instance);
}

/// One indexed draw of `count` indices from `first`, each index value plus `vertex_offset`, as
/// instance `first_instance`.
pub fn draw_indexed(device: &Device, cmd: vk::CommandBuffer, first: u32, count: u32, vertex_offset: i32, first_instance: u32) {
    // SAFETY: `cmd` is recording inside a rendering instance with a pipeline and the scene's buffers
    // bound; the range was validated against the index buffer, and the offset keeps every vertex
    // within the bound vertex buffer (raster_color.rs).
    unsafe { device.raw.cmd_draw_indexed(cmd, count, 1, first, vertex_offset, first_instance) };
}

/// A material's texture array as a set binds it (`material_textures` in material_inputs.glsl).
pub type MaterialTextures<'s> = [(&'s Image, &'s Sampler); MATERIAL_TEXTURES as usize];

/// One pipeline's descriptor sets for a sequence of draws, alike but for the material textures:
/// one set per distinct texture array among the draws' meshes, so that no shader picks a texture
/// by a dynamic index into a descriptor array (that needs shaderSampledImageArrayDynamicIndexing).
/// A scene without surface inputs binds no textures: one set serves every draw.
pub struct MaterialSets {
    sets: Vec<vk::DescriptorSet>,
    /// Each draw's set (an index into `sets`), in draw order.
    of_draw: Vec<usize>,
}

impl MaterialSets {
    /// The sets for draws of `meshes` (each draw's mesh, in draw order), each written by `write`
    /// with its material's textures (None for a scene without surface inputs). At least one set,
    /// with white texels where there are no draws, so that a pass can bind one before drawing.
    pub fn new<'s>(
        scene: &'s GpuScene,
        meshes: &[usize],
        mut write: impl FnMut(Option<MaterialTextures<'s>>) -> Result<vk::DescriptorSet>,
    ) -> Result<Self> {
        let Some(surface) = &scene.surface else {
            return Ok(MaterialSets { sets: vec![write(None)?], of_draw: vec![0; meshes.len()] });
        };
        let none = [NO_TEXTURE; MATERIAL_TEXTURES as usize];
        let mut keys = Vec::new();
        let mut of_draw = Vec::with_capacity(meshes.len());
        for &m in meshes {
            let key = surface.mesh_textures.get(m).copied().unwrap_or(none);
            let at = keys.iter().position(|&k| k == key).unwrap_or_else(|| {
                keys.push(key);
                keys.len() - 1
            });
            of_draw.push(at);
        }
        if keys.is_empty() {
            keys.push(none);
        }
        let sets = keys.iter().map(|&k| write(Some(surface.textures.material_bindings(k)))).collect::<Result<_>>()?;
        Ok(MaterialSets { sets, of_draw })
    }

    /// The set to bind with the pipeline, before the first draw.
    pub fn first(&self) -> vk::DescriptorSet {
        self.of_draw.first().map_or(self.sets[0], |&i| self.sets[i])
    }

    /// Draw `draw`'s set.
    pub fn of(&self, draw: usize) -> vk::DescriptorSet {
        self.sets[self.of_draw[draw]]
    }

    /// Binds draw `draw`'s set where `bound`, the set bound now, is another, and makes it `bound`.
    pub fn bind_for(
        &self,
        device: &Device,
        cmd: vk::CommandBuffer,
        pipeline: &Pipeline,
        draw: usize,
        bound: &mut vk::DescriptorSet,
    ) {
        let set = self.of(draw);
        if set != *bound {
            // SAFETY: `cmd` is recording with `pipeline` bound; the set was allocated for its
            // layout and lives until the frame's fence signals. The push constants stay: the
            // layout is the same.
            unsafe { device.raw.cmd_bind_descriptor_sets(cmd, pipeline.bind_point, pipeline.layout, 0, &[set], &[]) };
            *bound = set;
        }
    }
}
