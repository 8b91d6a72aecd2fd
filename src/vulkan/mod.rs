//! The Vulkan layer: thin RAII wrappers, one concept per file, each `unsafe` block with a SAFETY
//! note. (The passes record their own draw and dispatch commands, with SAFETY notes of their own.)
//!
//! Ownership is RAII: each wrapper holds an `Arc<Device>` and destroys its handle in `Drop`; the
//! [`Device`] destroys the logical device only when the last wrapper is gone, and holds the
//! [`Instance`], which goes last. So destruction order is right by construction.

pub mod access;
pub mod commands;
pub mod debug;
pub mod descriptors;
pub mod device;
pub mod instance;
pub mod memory;
pub mod pipeline;
pub mod pipeline_cache;
pub mod query;
pub mod report;

pub use access::{Access, Tracker, Use};
pub use commands::Commands;
pub use debug::ValidationLog;
pub use descriptors::{DescriptorPool, SetWriter};
pub use device::{Device, DeviceInfo, DeviceSelector};
pub use instance::Instance;
pub use memory::{Buffer, BufferRange, Image, MemoryLocation};
pub use pipeline::{Pipeline, Pipelines};
pub use pipeline_cache::{CacheLocation, PipelineCache};
