//! The Vulkan layer: thin RAII wrappers, one concept per file, each `unsafe` block with a SAFETY
//! note. (The passes record their own draw and dispatch commands, with SAFETY notes of their own.)
//!
//! Ownership is RAII: each wrapper holds an `Arc<Device>` and destroys its handle in `Drop`; the
//! [`Device`] destroys the logical device only when the last wrapper is gone, and holds the
//! [`Instance`], which goes last. So destruction order is right by construction.

pub mod access;
pub mod capabilities;
pub mod commands;
pub mod debug;
pub mod descriptors;
pub mod device;
pub mod faults;
pub mod instance;
pub mod memory;
pub mod pipeline;
pub mod pipeline_cache;
pub mod profile;
pub mod query;
pub mod report;
pub mod sampler;
pub mod valid_usage;

pub use access::{Access, Tracker, Use};
pub use capabilities::{Capabilities, CapabilityFilter, Feature, FormatUse, Need};
pub use commands::Commands;
pub use debug::ValidationLog;
pub use descriptors::{DescriptorPool, SetWriter};
pub use device::{Device, DeviceInfo, DeviceRequest, DeviceSelector};
pub use faults::{FaultPlan, FaultTarget};
pub use instance::Instance;
pub use memory::{Buffer, BufferRange, Image, MemoryLocation};
pub use pipeline::{Pipeline, Pipelines};
pub use pipeline_cache::{CacheLocation, PipelineCache};
pub use profile::DeviceProfile;
pub use sampler::Sampler;

/// The result of a Vulkan call made without a device (instance-level calls) as an [`Error`].
pub(crate) fn vk_call<T>(call: &'static str, result: ash::prelude::VkResult<T>) -> crate::Result<T> {
    result.map_err(|r| crate::Error::vk(call, r))
}
