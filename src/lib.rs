//! illume — a headless Vulkan compute-shader shading engine on raw `ash`.
//!
//! Data flow of one frame (see README.md):
//! glTF → [`scene::Scene`] (validated, world space) → [`renderer::GpuScene`] → G-buffer pass
//! (graphics) → lighting pass (compute, multi-light Blinn-Phong) → readback → PNG / EXR.
//!
//! The f64 reference in [`reference`](mod@reference) evaluates the same equation on the CPU; [`compare`] measures
//! GPU images against it, on the analytic scenes of [`scene::builtin`]. The programs that measure
//! the engine (chart, benchmarks, stability suite) are the `illume-lab` crate; the command line is
//! `illume-cli`.

pub mod aov;
pub mod auto;
pub mod batch;
pub mod camera;
pub mod compare;
pub mod error;
pub mod gbuffer_layout;
pub mod gpu;
pub mod options;
pub mod output;
pub mod passes;
pub mod random;
pub mod reference;
pub mod renderer;
pub mod resources;
pub mod scene;
pub mod vulkan;

pub use error::{Error, Result};
pub use options::{RenderOptions, SpecularModel};
pub use renderer::{Context, ContextOptions, RenderOutput};
pub use resources::{FrameTargets, GpuScene};
pub use scene::Scene;

/// The camera a render uses: `key` (index or name) if given, else the scene's first camera, else one
/// that frames the scene's bounds.
pub fn choose_camera(scene: &Scene, key: Option<&str>) -> Result<scene::Camera> {
    match key {
        Some(k) => scene.find_camera(k).cloned().ok_or_else(|| {
            let names: Vec<String> = scene
                .cameras
                .iter()
                .enumerate()
                .map(|(i, c)| {
                    format!("{i}{}", c.name.as_ref().map(|n| format!(" '{}'", scene::printable(n))).unwrap_or_default())
                })
                .collect();
            Error::Options(format!(
                "unknown camera '{}' (scene cameras: {})",
                scene::printable(k),
                if names.is_empty() { "none".into() } else { names.join(", ") }
            ))
        }),
        None => Ok(scene.cameras.first().cloned().unwrap_or_else(|| camera::framing_camera(scene))),
    }
}
