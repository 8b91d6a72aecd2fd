//! Samplers: how a shader's `texture()` reads an image — filters within and between mip levels,
//! and what coordinates outside [0, 1] wrap to. A sampler is separate from the image in Vulkan; a
//! combined image sampler descriptor pairs the two.

use super::device::Device;
use crate::error::{Error, Result};
use ash::vk;
use std::sync::atomic::Ordering;
use std::sync::Arc;

pub struct Sampler {
    device: Arc<Device>,
    pub raw: vk::Sampler,
}

impl Sampler {
    /// A sampler from `info` (the caller chooses filters, wrap modes and the LOD range).
    pub fn new(device: &Arc<Device>, info: &vk::SamplerCreateInfo<'_>, name: &str) -> Result<Self> {
        // VUID-vkCreateSampler-maxSamplerAllocationCount-04110: at most this many samplers alive.
        let (live, max) = (device.live.samplers.load(Ordering::Relaxed), device.capabilities.limits.max_sampler_allocation_count);
        if live >= max {
            return Err(Error::Unsupported(format!(
                "{name} needs sampler {}; {} allows {max} at once (maxSamplerAllocationCount, \
                 VUID-vkCreateSampler-maxSamplerAllocationCount-04110)",
                live + 1,
                device.capabilities.name
            )));
        }
        // SAFETY: a valid create-info; destroyed in Drop.
        let raw = device.create("vkCreateSampler", || unsafe { device.raw.create_sampler(info, None) })?;
        device.live.samplers.fetch_add(1, Ordering::Relaxed);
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
        self.device.live.samplers.fetch_sub(1, Ordering::Relaxed);
    }
}
