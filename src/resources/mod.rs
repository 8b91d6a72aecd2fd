//! What the passes render from and into: a scene's buffers ([`GpuScene`], uploaded once), one image
//! size's targets ([`FrameTargets`]), both made on a [`Context`](crate::Context) and kept by the
//! caller for as long as they are useful; and the per-frame buffers the context keeps
//! ([`FrameBuffers`]).

mod frame_buffers;
mod gpu_scene;
mod targets;
mod textures;

pub use frame_buffers::{FrameBufferSizes, FrameBuffers};
pub use gpu_scene::{GpuScene, SurfaceInputs};
pub use targets::{blend_layer, FrameTargets, MaterialTargets, BLEND_LAYER_FORMAT, MATERIAL_INPUT_FORMAT, OUTPUT_FORMAT};
pub use textures::{AlphaUse, GpuTextures};
