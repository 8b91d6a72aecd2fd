//! A scene's GPU resources: vertex, index and material buffers in device-local memory, uploaded once
//! through a staging buffer. Lights are per frame (they are made camera-relative for each view).

use crate::error::{Error, Result};
use crate::gpu::interface::{MATERIAL_TEXTURES, NO_TEXTURE, UNIFORM_MATERIALS};
use crate::gpu::{GpuMaterial, GpuMaterialInputs};
use crate::passes::windows::{self, Piece};
use crate::renderer::Context;
use crate::resources::{AlphaUse, GpuTextures};
use crate::scene::{AlphaMode, MeshRange, Scene};
use crate::vulkan::{Buffer, Device, Feature, MemoryLocation};
use ash::vk;
use std::sync::Arc;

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
    /// Each mesh as the pieces the storage-window passes draw and light it in: the whole mesh
    /// where the scene fits the device's maxStorageBufferRange (passes/windows.rs).
    pub pieces: Vec<Vec<Piece>>,
    /// What the material-input pipelines read: only for scenes with surface inputs (textures,
    /// vertex colours, alpha masks); None draws the scene with the untextured pipelines.
    pub surface: Option<SurfaceInputs>,
}

/// A textured or vertex-coloured scene's extra GPU data.
pub struct SurfaceInputs {
    /// `Scene::surface`: the second vertex buffer (texture coordinates, COLOR_0, tangents).
    pub vertices: Buffer,
    /// Each material's texture slots and alpha (`MaterialInputs` in material_inputs.glsl).
    pub materials: Buffer,
    pub textures: GpuTextures,
    /// Each mesh's material's base colour, emissive and normal map textures (`Scene::textures`
    /// indices, NO_TEXTURE where a slot has none; all NO_TEXTURE for a mesh without indices): the
    /// `material_textures` its draws bind (GpuTextures::material_bindings). One material per mesh
    /// is what scene validation checks of a scene with surface inputs.
    pub mesh_textures: Vec<[u32; MATERIAL_TEXTURES as usize]>,
}

impl GpuScene {
    /// What the upload drew differently from the scene: textures larger than the device allows,
    /// uploaded smaller (one line each, in the words of `Scene::warnings`).
    pub fn warnings(&self) -> &[String] {
        self.surface.as_ref().map_or(&[], |s| &s.textures.warnings)
    }

    pub fn new(ctx: &Context, scene: &Scene) -> Result<Self> {
        ctx.device.alive()?;
        let index_count = u32::try_from(scene.indices.len()).map_err(|_| Error::InvalidScene("more than 2³² indices".into()))?;
        check_index_values(&ctx.device, scene.vertices.len())?;
        let vertex_count = scene.vertices.len() as u32;
        let meshes = if scene.meshes.is_empty() && index_count > 0 {
            vec![crate::scene::MeshRange { name: "scene".into(), first_index: 0, index_count, first_vertex: 0, vertex_count }]
        } else {
            scene.meshes.clone()
        };
        let pieces =
            windows::pieces(&ctx.device.capabilities, &meshes, &scene.indices, scene.vertices.len(), scene.has_surface_inputs())?;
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
        let surface = if scene.has_surface_inputs() {
            let inputs: Vec<GpuMaterialInputs> = scene.materials.iter().map(GpuMaterialInputs::new).collect();
            let mesh_textures = meshes.iter().map(|m| mesh_textures(scene, &inputs, m)).collect();
            Some(SurfaceInputs {
                vertices: upload(
                    ctx,
                    bytemuck::cast_slice(&scene.surface),
                    // Also read as storage: COLOR_0 in the per-vertex and per-triangle lighting.
                    vk::BufferUsageFlags::VERTEX_BUFFER | vk::BufferUsageFlags::STORAGE_BUFFER,
                    "scene surface",
                )?,
                materials: upload(ctx, bytemuck::cast_slice(&inputs), vk::BufferUsageFlags::STORAGE_BUFFER, "material inputs")?,
                textures: GpuTextures::new(ctx, &scene.textures, &alpha_uses(scene))?,
                mesh_textures,
            })
        } else {
            None
        };
        let bounds = meshes
            .iter()
            .map(|m| {
                let range =
                    m.first_vertex as usize..(m.first_vertex as usize + m.vertex_count as usize).min(scene.vertices.len());
                crate::scene::bounds(scene.vertices.get(range).unwrap_or(&[]).iter().map(|v| v.position))
            })
            .collect();
        Ok(GpuScene { vertices, indices, materials, material_count, index_count, vertex_count, meshes, bounds, pieces, surface })
    }

    /// The device the scene's buffers were made on.
    pub fn device(&self) -> &Arc<Device> {
        self.vertices.device()
    }
}

/// Indexed draws take index values up to maxDrawIndexedIndexValue, 2^32 − 2 with fullDrawIndexUint32
/// (enabled where the device has it). Every index is below the vertex count (scene validation), so
/// the count bounds them.
fn check_index_values(device: &Device, vertices: usize) -> Result<()> {
    let caps = &device.capabilities;
    let limit =
        if caps.has_feature(Feature::FullDrawIndexUint32) { u32::MAX - 1 } else { caps.limits.max_draw_indexed_index_value };
    let highest = vertices.saturating_sub(1) as u64;
    if highest > limit as u64 {
        return Err(Error::Unsupported(format!(
            "drawing the scene's {vertices} vertices needs index values up to {highest}; {} draws index values up to \
             {limit} (maxDrawIndexedIndexValue, without the fullDrawIndexUint32 feature)",
            caps.name
        )));
    }
    Ok(())
}

/// The textures of `mesh`'s material, slot by slot as the shaders read them (`inputs`, the
/// MaterialInputs buffer's contents): the material of its first index's vertex, which every vertex
/// its indices reach shares (scene validation).
fn mesh_textures(scene: &Scene, inputs: &[GpuMaterialInputs], mesh: &MeshRange) -> [u32; MATERIAL_TEXTURES as usize] {
    let first = (mesh.index_count > 0).then(|| scene.indices.get(mesh.first_index as usize)).flatten();
    let material = first.and_then(|&i| scene.vertices.get(i as usize)).and_then(|v| inputs.get(v.material as usize));
    material.map_or([NO_TEXTURE; MATERIAL_TEXTURES as usize], |m| [m.base.which[0], m.emissive.which[0], m.normal.which[0]])
}

/// How each texture's alpha is averaged into its mip levels: as coverage where a MASK or BLEND
/// material's base colour is the texture (where an opaque material uses it too, the coverage use
/// wins: it is the one whose edges show).
fn alpha_uses(scene: &Scene) -> Vec<AlphaUse> {
    let mut uses = vec![AlphaUse::Channel; scene.textures.len()];
    for m in &scene.materials {
        if let (Some(base), AlphaMode::Mask { .. } | AlphaMode::Blend) = (m.inputs.base_color, m.inputs.alpha_mode) {
            if let Some(u) = uses.get_mut(base.texture as usize) {
                *u = AlphaUse::Coverage;
            }
        }
    }
    uses
}

/// Creates a device-local buffer holding `bytes`: written into a staging buffer in host memory, then
/// copied by the GPU, because device-local memory need not be host-visible (on discrete GPUs it is not).
fn upload(ctx: &Context, bytes: &[u8], usage: vk::BufferUsageFlags, name: &str) -> Result<Buffer> {
    let device = &ctx.device;
    let size = bytes.len() as u64;
    let mut staging =
        Buffer::new(device, size, vk::BufferUsageFlags::TRANSFER_SRC, MemoryLocation::Staging, &format!("{name} staging"))?;
    staging.write(bytes)?;
    let buffer = Buffer::new(device, size, usage | vk::BufferUsageFlags::TRANSFER_DST, MemoryLocation::GpuOnly, name)?;
    if size > 0 {
        // No barrier after the copy: the submission's fence signal is a memory dependency whose
        // first access scope is every device access (the copy's writes are made available), the
        // host waits for it before the next vkQueueSubmit, and that submission's implicit memory
        // dependency on prior host operations has every device access as its second access scope
        // (the available writes are made visible to vertex input and shader reads alike): one
        // chain (Vulkan spec, Synchronization: "Fences", "Host Write Ordering Guarantees").
        ctx.submit(&format!("upload {name}"), |cmd| crate::vulkan::commands::copy_buffer(device, cmd, &staging, &buffer, size))?;
    }
    Ok(buffer)
}
