//! What every frame records with, made once per context and reused: the command buffer and its
//! fence, the descriptor pool (reset each frame), the timestamp and statistics queries, and the
//! per-frame buffers (grown when a frame needs more).

use crate::error::Result;
use crate::resources::{FrameBuffers, MaterialTargets};
use crate::vulkan::descriptors::PoolCounts;
use crate::vulkan::query::TimestampPool;
use crate::vulkan::{Commands, DescriptorPool, Device};
use std::sync::Arc;
use std::time::Duration;

/// The most passes a frame times (vertex and triangle lighting, G-buffer, tile culling, lighting,
/// raster, readback).
const MAX_PASSES: u32 = 8;
/// What the descriptor pool first holds: what one method's frame of the textured example takes
/// (counted: its Phong frame with a blended mesh takes 6 sets, one per material for the G-buffer's
/// draws, 4 storage images, 15 storage buffers, 2 uniform buffers and five 3-texture arrays; its flat
/// frame 26 storage buffers). A frame that takes more makes the pool grow to what it took
/// (DescriptorPool), so that frames of several methods, of more materials, or of a scene split into
/// windows, get a pool their size after the first of them.
const FIRST_POOL: PoolCounts = PoolCounts { sets: 6, descriptors: [8, 26, 4, 15, 4] };

pub(crate) struct FrameResources {
    pub commands: Commands,
    pub descriptors: DescriptorPool,
    pub timestamps: TimestampPool,
    pub buffers: FrameBuffers,
    /// The G-buffer's material-input images of the last textured frame's size (made when a frame
    /// first needs them, so untextured rendering never allocates them).
    pub material_targets: Option<MaterialTargets>,
}

impl FrameResources {
    /// The material-input images for `extent`, made (or remade for a new size) on first use.
    pub fn material_targets(&mut self, device: &Arc<Device>, extent: ash::vk::Extent2D) -> Result<&MaterialTargets> {
        if self.material_targets.as_ref().is_none_or(|t| t.tint.extent != extent) {
            // The previous frame has completed (each frame waits on its fence), so nothing uses the old pair.
            self.material_targets = None;
            self.material_targets = Some(MaterialTargets::new(device, extent)?);
        }
        Ok(self.material_targets.as_ref().expect("made above"))
    }

    pub fn new(device: &Arc<Device>, fence_timeout: Duration) -> Result<Self> {
        Ok(FrameResources {
            commands: Commands::with_timeout(device, fence_timeout)?,
            descriptors: DescriptorPool::new(device, FIRST_POOL, "frame descriptors")?,
            timestamps: TimestampPool::new(device, MAX_PASSES)?,
            buffers: FrameBuffers::default(),
            material_targets: None,
        })
    }
}
