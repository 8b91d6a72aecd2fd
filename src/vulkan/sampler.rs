//! Samplers: how a shader's `texture()` reads an image — filters within and between mip levels,
//! and what coordinates outside [0, 1] wrap to. A sampler is separate from the image in Vulkan; a
//! combined image sampler descriptor pairs the two.

use super::device::Device;
use crate::error::Result;
use ash::vk;
use std::sync::Arc;

pub struct Sampler {
    device: Arc<Device>,
    pub raw: vk::Sampler,
}

impl Sampler {
    /// A sampler from `info` (the caller chooses filters, wrap modes and the LOD range).
    pub fn new(device: &Arc<Device>, info: &vk::SamplerCreateInfo<'_>, name: &str) -> Result<Self> {
        // SAFETY: a valid create-info; destroyed in Drop.
        let raw = device.create("vkCreateSampler", || unsafe { device.raw.create_sampler(info, None) })?;
        device.name(raw, name);
        Ok(Sampler { device: device.clone(), raw })
    }
}

impl Drop for Sampler {
    fn drop(&mut self) {
        if self.device.hung() {
            return;
        }
        // SAFETY: the owner guarantees no frame that samples through it is still running.
        unsafe { self.device.raw.destroy_sampler(self.raw, None) };
    }
}
