//! The passes of a frame, one file each, named like its GLSL. Each pass is one struct that holds
//! everything about it — its pipeline (chosen and created in `new`), its descriptor set (bound by
//! the shader's binding names), its parameters — and implements [`Pass`]: the images and buffers it
//! uses and how ([`Pass::uses`], from which the [`Recorder`] derives every barrier), and its
//! commands ([`Pass::record`]). A frame is a list of passes (src/renderer/frame.rs).

pub mod background;
pub mod blend_composite;
pub mod gbuffer;
pub mod lighting;
pub mod lit_rect;
pub mod needs;
pub mod plan;
pub mod raster;
pub mod raster_color;
pub mod readback;
mod recorder;
pub mod surface_lighting;
pub mod tile_culling;
pub mod windows;

pub use plan::{FrameConstants, FrameInputs, MeshPlan};
pub use recorder::Recorder;

use crate::vulkan::{Capabilities, Device, Use};
use ash::vk;

/// The fallbacks the passes take on a device with `caps` in the frames that need them (material
/// inputs with mesh ids, blended meshes, per-pixel lighting, surface lighting with material inputs),
/// for the context to list beside its own ([`needs::DeviceChoices`]).
pub fn frame_fallbacks(caps: &Capabilities) -> Vec<needs::Fallback> {
    use crate::options::ShadingMethod;
    use needs::{Fallback, SurfaceFetch};
    let mut fallbacks = Vec::new();
    let invocations = caps.limits.max_compute_work_group_invocations;
    if needs::narrow_strip(invocations) < lighting::NARROW_STRIP || needs::tile_rows(invocations) < crate::gpu::interface::TILE {
        fallbacks.push(Fallback::NarrowWorkgroups);
    }
    let storage = needs::surface_storage_buffers(ShadingMethod::Flat, true, SurfaceFetch::Storage);
    if storage > caps.limits.max_per_stage_descriptor_storage_buffers {
        fallbacks.push(Fallback::SurfaceUniformFetch);
    }
    if gbuffer::GBufferDraws::choose(caps, true, true).is_ok_and(|d| d == gbuffer::GBufferDraws::Two) {
        fallbacks.push(Fallback::GBufferTwoDraws);
    }
    if raster_color::BlendTarget::choose(caps).is_ok_and(|t| t == raster_color::BlendTarget::Layer) {
        fallbacks.push(Fallback::BlendLayer);
    }
    fallbacks
}

pub trait Pass {
    /// The name its timestamps carry (`illume profile` prints it); None: not timed on its own.
    fn timestamp(&self) -> Option<&'static str>;
    /// Every image and buffer the pass reads or writes, with how. Each use's comment says why it
    /// needs what it needs: the recorder turns the change from each resource's previous use into
    /// the barrier before the pass.
    fn uses(&self) -> Vec<Use<'_>>;
    /// Its commands. Every barrier it needs has been recorded before.
    fn record(&self, device: &Device, cmd: vk::CommandBuffer);
}

/// A pass the frame may not have: None records nothing.
impl<P: Pass> Pass for Option<P> {
    fn timestamp(&self) -> Option<&'static str> {
        self.as_ref().and_then(P::timestamp)
    }

    fn uses(&self) -> Vec<Use<'_>> {
        self.as_ref().map_or(Vec::new(), P::uses)
    }

    fn record(&self, device: &Device, cmd: vk::CommandBuffer) {
        if let Some(pass) = self {
            pass.record(device, cmd);
        }
    }
}

/// The METHOD macro value of a method's surface lighting and colour raster shader variants.
fn method_code(method: crate::options::ShadingMethod) -> u32 {
    use crate::gpu::interface::method;
    use crate::options::ShadingMethod;
    match method {
        ShadingMethod::Flat => method::FLAT,
        ShadingMethod::Gouraud => method::GOURAUD,
        ShadingMethod::Forward => method::FORWARD,
        ShadingMethod::Phong => unreachable!("Phong meshes are drawn by the G-buffer pass"),
    }
}
