//! The renderer's front door. What lives long sits in [`Context`] (instance, device, command pool,
//! pipelines); what belongs to one scene sits in [`GpuScene`]; what belongs to one image size sits in
//! [`FrameTargets`]. One process renders many scenes and frames on one Context.

mod context;
mod frame;
mod gbuffer_readback;
mod gpu_scene;
mod record;
mod screen_rect;
mod targets;

pub use context::{Context, ContextOptions};
pub use frame::{EncodedGBuffer, GBufferReadback, RenderOutput};
pub use gpu_scene::GpuScene;
pub use targets::{FrameTargets, OUTPUT_FORMAT};
