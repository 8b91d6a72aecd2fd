//! The renderer's front door. What lives long sits in [`Context`] (instance, device, pipelines,
//! the reusable frame resources); a frame is recorded by [`Context::render_into`] (frame.rs) from
//! the passes in src/passes/. One process renders many scenes and frames on one Context.

mod context;
mod frame;
mod frame_info;
mod frame_resources;

pub use context::{Context, ContextOptions};
pub use frame::RenderOutput;
pub use frame_info::{FramePlan, HostPhases};
