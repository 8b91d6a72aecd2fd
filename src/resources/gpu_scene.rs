//! A scene's GPU resources: vertex, index and material buffers in device-local memory, uploaded once
//! through a staging buffer. Lights are per frame (they are made camera-relative for each view).

use crate::error::{Error, Result};
use crate::gpu::interface::UNIFORM_MATERIALS;
use crate::gpu::GpuMaterial;
use crate::renderer::Context;
use crate::scene::Scene;
use crate::vulkan::{Buffer, MemoryLocation};
use ash::vk;

pub struct GpuScene {
    pub vertices: Buffer,
    pub indices: Buffer,
    /// The scene's materials, padded with zeroed (never read) ones to at least UNIFORM_MATERIALS, so
    /// that the lighting pass's uniform-buffer view of them is always in bounds.
    pub materials: Buffer,
    /// The scene's own materials (without the padding).
    pub material_count: usize,
    pub index_count: u32,
    pub vertex_count: u32,
    /// The scene's mesh ranges (one covering everything for a scene built without them).
    pub meshes: Vec<crate::scene::MeshRange>,
    /// Each mesh's world-space bounding box (None for a mesh without vertices).
    pub bounds: Vec<Option<crate::scene::Bounds>>,
}

impl GpuScene {
    pub fn new(ctx: &Context, scene: &Scene) -> Result<Self> {
        let index_count = u32::try_from(scene.indices.len()).map_err(|_| Error::InvalidScene("more than 2³² indices".into()))?;
        let mut materials: Vec<GpuMaterial> = scene.materials.iter().map(GpuMaterial::new).collect();
        let material_count = materials.len();
        materials.resize(material_count.max(UNIFORM_MATERIALS as usize), bytemuck::Zeroable::zeroed());
        let vertices = upload(
            ctx,
            bytemuck::cast_slice(&scene.vertices),
            vk::BufferUsageFlags::VERTEX_BUFFER | vk::BufferUsageFlags::STORAGE_BUFFER,
            "scene vertices",
        )?;
        let indices = upload(
            ctx,
            bytemuck::cast_slice(&scene.indices),
            vk::BufferUsageFlags::INDEX_BUFFER | vk::BufferUsageFlags::STORAGE_BUFFER,
            "scene indices",
        )?;
        let materials = upload(
            ctx,
            bytemuck::cast_slice(&materials),
            vk::BufferUsageFlags::STORAGE_BUFFER | vk::BufferUsageFlags::UNIFORM_BUFFER,
            "scene materials",
        )?;
        let vertex_count = scene.vertices.len() as u32;
        let meshes = if scene.meshes.is_empty() && index_count > 0 {
            vec![crate::scene::MeshRange { name: "scene".into(), first_index: 0, index_count, first_vertex: 0, vertex_count }]
        } else {
            scene.meshes.clone()
        };
        let bounds = meshes
            .iter()
            .map(|m| {
                let range =
                    m.first_vertex as usize..(m.first_vertex as usize + m.vertex_count as usize).min(scene.vertices.len());
                crate::scene::bounds(scene.vertices.get(range).unwrap_or(&[]).iter().map(|v| v.position))
            })
            .collect();
        Ok(GpuScene { vertices, indices, materials, material_count, index_count, vertex_count, meshes, bounds })
    }
}

/// Creates a device-local buffer holding `bytes`: written into a host-visible staging buffer, then
/// copied by the GPU, because device-local memory need not be host-visible (on discrete GPUs it is not).
fn upload(ctx: &Context, bytes: &[u8], usage: vk::BufferUsageFlags, name: &str) -> Result<Buffer> {
    let device = &ctx.device;
    let size = bytes.len() as u64;
    let staging =
        Buffer::new(device, size, vk::BufferUsageFlags::TRANSFER_SRC, MemoryLocation::CpuToGpu, &format!("{name} staging"))?;
    staging.write(bytes)?;
    let buffer = Buffer::new(device, size, usage | vk::BufferUsageFlags::TRANSFER_DST, MemoryLocation::GpuOnly, name)?;
    if size > 0 {
        // The submit waits for completion, which also makes the copy visible to later submissions.
        ctx.submit(&format!("upload {name}"), |cmd| crate::vulkan::commands::copy_buffer(device, cmd, &staging, &buffer, size))?;
    }
    Ok(buffer)
}
