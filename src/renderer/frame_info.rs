//! What a frame reports beside its image, for profilers: the choices the renderer made for it
//! ([`FramePlan`]) and where the host's time inside [`Context::render_into`](super::Context::render_into)
//! went ([`HostPhases`]).

use crate::options::ShadingMethod;
use crate::passes::lighting::LightingPlan;

/// The choices one frame was rendered with, as the renderer made them (an option such as tiled
/// culling is only a permission: below a few lights the loop is unrolled and no tile pass runs).
#[derive(Clone, Debug, Default)]
pub struct FramePlan {
    /// Each mesh's shading method, in scene order (`--shading auto` decides per mesh).
    pub methods: Vec<ShadingMethod>,
    /// The deferred half's light loop, lit rectangle and workgroup; None without Phong meshes.
    pub lighting: Option<LightingPlan>,
    /// The G-buffer's formats as made: position, normal, material word, depth (the device may
    /// have made the requested layout or depth format fall back).
    pub gbuffer_formats: [ash::vk::Format; 4],
}

/// Host wall time of one frame's phases, in ms, in the order they run.
#[derive(Clone, Copy, Debug, Default)]
pub struct HostPhases {
    /// Choosing methods and the light loop, writing the lights, allocating descriptor sets and
    /// making (on first use: creating and compiling) the passes' pipelines.
    pub prepare_ms: f64,
    /// Recording the command buffer.
    pub record_ms: f64,
    /// Submitting it and waiting for its fence: the GPU's work as the host sees it (on lavapipe
    /// also the shader JIT of a pipeline's first use).
    pub submit_wait_ms: f64,
    /// Reading back the image and the queries.
    pub readback_ms: f64,
}
