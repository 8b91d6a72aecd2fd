//! The Vulkan layer: every `unsafe` block of illume lives under this module, each with a SAFETY note.
//!
//! Ownership is RAII: each wrapper holds an `Arc<Device>` and destroys its handle in `Drop`; the
//! [`Device`] destroys the logical device only when the last wrapper is gone, and holds the
//! [`Instance`], which goes last. So destruction order is right by construction.

pub mod barrier;
pub mod commands;
pub mod debug;
pub mod descriptors;
pub mod device;
pub mod instance;
pub mod memory;
pub mod pipeline;
pub mod query;

pub use commands::CommandPool;
pub use debug::ValidationLog;
pub use device::{Device, DeviceInfo, DeviceSelector};
pub use instance::Instance;
pub use memory::{Buffer, Image, MemoryLocation};
