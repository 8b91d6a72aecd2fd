//! The long-lived part: instance, device, the pipelines made so far (and the VkPipelineCache they
//! are made through), and one frame's worth of reusable resources.

use super::frame_resources::FrameResources;
use crate::error::Result;
use crate::vulkan::{CacheLocation, Device, DeviceSelector, Instance, PipelineCache, Pipelines};
use ash::vk;
use std::sync::{Arc, Mutex, MutexGuard};

#[derive(Clone, Debug, Default)]
pub struct ContextOptions {
    /// Enable the Khronos validation layer, with synchronization validation; warnings and errors
    /// are collected (see [`Context::take_validation_messages`]). Also enabled by the env var
    /// ILLUME_VALIDATION=1.
    pub validation: bool,
    pub device: DeviceSelector,
    /// Where the pipeline cache lives on disk (default: the XDG cache directory).
    pub pipeline_cache: CacheLocation,
}

/// One device and what lives as long as it. `Context` is `Sync`: the pipelines are behind a mutex,
/// and so is everything one frame records with (command buffer, fence, descriptor pool, queries,
/// per-frame buffers) — frames from several threads take turns.
pub struct Context {
    // Field order is drop order: the frame's resources and the pipelines go before the device.
    frame: Mutex<FrameResources>,
    pub pipelines: Pipelines,
    pub device: Arc<Device>,
}

impl Context {
    pub fn new(options: &ContextOptions) -> Result<Self> {
        let validation = options.validation || std::env::var("ILLUME_VALIDATION").is_ok_and(|v| v == "1");
        let instance = Arc::new(Instance::new(validation)?);
        let device = Device::new(instance, &options.device)?;
        let cache = PipelineCache::open(&device, &options.pipeline_cache)?;
        log::debug!("{cache}");
        let frame = FrameResources::new(&device)?;
        Ok(Context { frame: Mutex::new(frame), pipelines: Pipelines::new(cache), device })
    }

    /// Validation warnings and errors since the last call (always empty without validation).
    pub fn take_validation_messages(&self) -> Vec<String> {
        self.device.instance.validation.take()
    }

    /// The frame resources, for one frame at a time.
    pub(crate) fn frame(&self) -> MutexGuard<'_, FrameResources> {
        self.frame.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Records commands with `record`, submits them and waits (uploads).
    pub(crate) fn submit<R>(&self, name: &str, record: impl FnOnce(vk::CommandBuffer) -> R) -> Result<R> {
        self.frame().commands.run(name, record)
    }
}
