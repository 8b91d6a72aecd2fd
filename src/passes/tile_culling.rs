//! Tile culling pass (glsl/tile_culling.comp): one compute invocation per 16×16 tile of the lit
//! rectangle bounds the tile's G-buffer positions and lists the point and spot lights that can reach
//! them, for the lighting pass (glsl/lighting.comp) to loop over.

use super::lighting::{piece_params, LightLoop, LightingPlan};
use super::plan::FrameInputs;
use super::Pass;
use crate::error::Result;
use crate::gpu::features::lighting_constants;
use crate::gpu::interface::{variant_name, TILE, TILE_LIST_HEADER_WORDS};
use crate::gpu::reflection::{tile_culling_comp as b, variant};
use crate::options::SpecularModel;
use crate::vulkan::pipeline::{DispatchPiece, Pipeline};
use crate::vulkan::{Access, Device, Use};
use ash::vk;
use std::sync::Arc;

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
/// every light up to [`MAX_TILE_LIGHTS`], less where the buffer would pass [`MAX_LIST_WORDS`] or
/// the `max_binding` bytes one storage buffer binding may hold (maxStorageBufferRange).
pub fn list_capacity(local_lights: u32, tile_count: u32, max_binding: u32) -> u32 {
    let words = MAX_LIST_WORDS.min(max_binding as u64 / 4);
    let by_memory = (words / tile_count.max(1) as u64).saturating_sub(TILE_LIST_HEADER_WORDS as u64).min(u32::MAX as u64) as u32;
    local_lights.min(MAX_TILE_LIGHTS).min(by_memory)
}

/// Bytes of the tile-list buffer: per tile its header (point and spot counts) and `capacity` entries.
pub fn list_bytes(tile_count: u32, capacity: u32) -> u64 {
    tile_count as u64 * (TILE_LIST_HEADER_WORDS as u64 + capacity as u64) * 4
}

pub struct TileCullingPass<'f> {
    f: &'f FrameInputs<'f>,
    plan: &'f LightingPlan,
    pipeline: Arc<Pipeline>,
    set: vk::DescriptorSet,
    /// One invocation per tile, in dispatches within maxComputeWorkGroupCount.
    pieces: Vec<DispatchPiece>,
}

impl<'f> TileCullingPass<'f> {
    /// None unless the lighting pass loops over tile lists made by this pass.
    pub fn new(f: &'f FrameInputs<'f>) -> Result<Option<Self>> {
        let Some(plan) = f.lighting.filter(|p| p.light_loop == LightLoop::Tiled) else { return Ok(None) };
        let layout = f.layout;
        let [p, n] = layout.axes();
        let shader = variant(&variant_name("tile_culling.comp", &[p, n, ('g', f.choices.subgroups.code())]))?;
        // Only the spot feature matters to culling; the specular model is irrelevant.
        let constants = lighting_constants(SpecularModel::BlinnPhong, f.features);
        let name = format!("tile culling {layout:?} {:?} {:?}", f.features, f.choices.subgroups);
        let pipeline = f.pipelines.get(name, |cache, name| Pipeline::compute(f.device, cache, shader, &constants, name))?;
        let set = f
            .descriptors
            .set(&pipeline)
            .storage_image(b::G_POSITION, &f.targets.position)
            .storage_image(b::G_MATERIAL, &f.targets.material)
            .storage_buffer(b::LIGHTS, f.buffers.lights())
            .storage_buffer(b::TILE_LISTS, f.buffers.tile_lists())
            .write("tile culling set")?;
        let (tx, ty) = plan.tiles;
        let pieces = pipeline.pieces([tx * ty, 1]);
        Ok(Some(TileCullingPass { f, plan, pipeline, set, pieces }))
    }
}

impl Pass for TileCullingPass<'_> {
    fn timestamp(&self) -> Option<&'static str> {
        Some("tile culling")
    }

    fn uses(&self) -> Vec<Use<'_>> {
        vec![
            // The G-buffer pass's attachment writes must have landed before the tiles are bounded.
            Use::image(&self.f.targets.position, Access::ComputeShaderRead),
            Use::image(&self.f.targets.material, Access::ComputeShaderRead),
            Use::buffer(self.f.buffers.lights(), Access::ComputeShaderRead),
            Use::buffer(self.f.buffers.tile_lists().buffer, Access::ComputeShaderWrite),
        ]
    }

    fn record(&self, _device: &Device, cmd: vk::CommandBuffer) {
        self.pipeline.bind(cmd, self.set);
        for piece in &self.pieces {
            self.pipeline.push(cmd, &piece_params(&self.plan.params, piece));
            // Each piece is within the limit (Pipeline::pieces): a refusal is a bug.
            self.pipeline.dispatch(cmd, piece.groups).unwrap_or_else(|e| panic!("{e}"));
        }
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
        assert_eq!(list_capacity(16, tx * ty, u32::MAX), 16);
        assert_eq!(list_capacity(4096, tx * ty, u32::MAX), MAX_TILE_LIGHTS);
        // 16384²: a million tiles share 64 MiB: 14 entries each; 6 in a 32 MiB binding.
        let (tx, ty) = tiles([0, 0, 16384, 16384]);
        assert_eq!(list_capacity(4096, tx * ty, u32::MAX), 14);
        assert_eq!(list_capacity(4096, tx * ty, 32 << 20), 6);
        assert!(list_bytes(tx * ty, 14) <= MAX_LIST_WORDS * 4);
    }
}
