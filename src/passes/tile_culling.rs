//! Tile culling pass (glsl/tile_culling.comp): one compute invocation per 16×16 tile of the lit
//! rectangle bounds the tile's G-buffer positions and lists the point and spot lights that can reach
//! them, for the lighting pass (glsl/lighting.comp) to loop over.

use crate::error::Result;
use crate::gbuffer_layout::GBufferLayout;
use crate::gpu_types::{spec_constants, LightingParams, SceneFeatures};
use crate::options::SpecularModel;
use crate::passes::lighting::TILE;
use crate::shaders::spirv;
use crate::vulkan::pipeline::{binding, Pipeline, ShaderModule};
use crate::vulkan::Device;
use ash::vk;
use std::sync::Arc;

/// Invocations (tiles) per workgroup, as in the shader.
pub const WORKGROUP: u32 = 64;

/// The most entries a tile's list holds; a tile reached by more lights loops over all of them.
pub const MAX_TILE_LIGHTS: u32 = 1024;

/// The tile-list buffer's size is capped at this many 32-bit words (64 MiB); a huge image gets
/// shorter lists instead (see [`list_capacity`]).
const MAX_LIST_WORDS: u64 = 16 << 20;

/// Tiles over `rect` ([x0, y0, x1, y1]), row by row.
pub fn tiles(rect: [u32; 4]) -> (u32, u32) {
    (rect[2].saturating_sub(rect[0]).div_ceil(TILE), rect[3].saturating_sub(rect[1]).div_ceil(TILE))
}

/// Entries per tile list for `local_lights` point and spot lights over `tile_count` tiles: room for
/// every light up to [`MAX_TILE_LIGHTS`], less where the buffer would pass [`MAX_LIST_WORDS`].
pub fn list_capacity(local_lights: u32, tile_count: u32) -> u32 {
    let by_memory = (MAX_LIST_WORDS / tile_count.max(1) as u64).saturating_sub(2).min(u32::MAX as u64) as u32;
    local_lights.min(MAX_TILE_LIGHTS).min(by_memory)
}

/// Bytes of the tile-list buffer: per tile a point count, a spot count and `capacity` entries.
pub fn list_bytes(tile_count: u32, capacity: u32) -> u64 {
    tile_count as u64 * (2 + capacity as u64) * 4
}

pub fn create_pipeline(device: &Arc<Device>, layout: GBufferLayout, features: SceneFeatures) -> Result<Pipeline> {
    let name = format!("tile_culling.comp.{}", layout.shader_suffix());
    let module = ShaderModule::new(device, spirv(&name)?, &name)?;
    use vk::DescriptorType as D;
    let c = vk::ShaderStageFlags::COMPUTE;
    // Bindings as declared in tile_culling.comp: position, material word, lights, tile lists.
    let set = [
        binding(0, D::STORAGE_IMAGE, c),
        binding(1, D::STORAGE_IMAGE, c),
        binding(2, D::STORAGE_BUFFER, c),
        binding(3, D::STORAGE_BUFFER, c),
    ];
    let push = vk::PushConstantRange { stage_flags: c, offset: 0, size: std::mem::size_of::<LightingParams>() as u32 };
    // Only SCENE_HAS_SPOT matters here; the specular model is irrelevant.
    Pipeline::compute(
        device,
        &module,
        &set,
        push,
        &spec_constants(SpecularModel::BlinnPhong, features),
        &format!("tile culling {} {features:?}", layout.shader_suffix()),
    )
}

/// Records the pass over the tiles of `rect`; `params` as for the lighting pass.
pub fn record(
    device: &Device,
    cmd: vk::CommandBuffer,
    pipeline: &Pipeline,
    set: vk::DescriptorSet,
    params: &LightingParams,
    rect: [u32; 4],
) {
    let (tx, ty) = tiles(rect);
    // SAFETY: `cmd` is recording outside a render pass; handles live until the fence signals.
    unsafe {
        device.raw.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::COMPUTE, pipeline.raw);
        device.raw.cmd_bind_descriptor_sets(cmd, vk::PipelineBindPoint::COMPUTE, pipeline.layout, 0, &[set], &[]);
        device.raw.cmd_push_constants(cmd, pipeline.layout, vk::ShaderStageFlags::COMPUTE, 0, bytemuck::bytes_of(params));
        device.raw.cmd_dispatch(cmd, (tx * ty).div_ceil(WORKGROUP).max(1), 1, 1);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn list_capacity_fits_every_light_until_the_memory_cap() {
        // 1080p: 120 × 68 tiles.
        let (tx, ty) = tiles([0, 0, 1920, 1080]);
        assert_eq!((tx, ty), (120, 68));
        assert_eq!(list_capacity(16, tx * ty), 16);
        assert_eq!(list_capacity(4096, tx * ty), MAX_TILE_LIGHTS);
        // 16384²: a million tiles share 64 MiB: 14 entries each.
        let (tx, ty) = tiles([0, 0, 16384, 16384]);
        assert_eq!(list_capacity(4096, tx * ty), 14);
        assert!(list_bytes(tx * ty, 14) <= MAX_LIST_WORDS * 4);
    }
}
