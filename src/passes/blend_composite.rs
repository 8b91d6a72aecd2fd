//! Blend composite pass (glsl/blend_composite.comp): on a device whose lit image format cannot
//! blend, lays the blend layer (what the blend layer pass blended the alpha-blended meshes into)
//! over the lit image, one invocation per pixel: image = c + t·image.

use super::plan::FrameInputs;
use super::Pass;
use crate::error::Result;
use crate::gpu::reflection::{blend_composite_comp as b, variant};
use crate::gpu::CompositeParams;
use crate::vulkan::pipeline::Pipeline;
use crate::vulkan::{Access, Device, Image, Use};
use ash::vk;
use std::sync::Arc;

/// The composite of one frame's blend layer over its lit image.
pub struct BlendCompositePass<'f> {
    f: &'f FrameInputs<'f>,
    layer: &'f Image,
    pipeline: Arc<Pipeline>,
    set: vk::DescriptorSet,
}

impl<'f> BlendCompositePass<'f> {
    /// None without a blend layer.
    pub fn new(f: &'f FrameInputs<'f>, layer: Option<&'f Image>) -> Result<Option<Self>> {
        let Some(layer) = layer else { return Ok(None) };
        let shader = variant("blend_composite.comp")?;
        let pipeline =
            f.pipelines.get("blend composite".into(), |cache, name| Pipeline::compute(f.device, cache, shader, &[], name))?;
        let set = f
            .descriptors
            .set(&pipeline)
            .storage_image(b::BLEND_LAYER, layer)
            .storage_image(b::LIT_IMAGE, &f.targets.output)
            .write("blend composite set")?;
        Ok(Some(BlendCompositePass { f, layer, pipeline, set }))
    }
}

impl Pass for BlendCompositePass<'_> {
    fn timestamp(&self) -> Option<&'static str> {
        None
    }

    fn uses(&self) -> Vec<Use<'_>> {
        vec![
            // The blend layer pass's blending must have landed; the lit image is read and written
            // in place, after the colour raster pass's writes.
            Use::image(self.layer, Access::ComputeShaderRead),
            Use::image(&self.f.targets.output, Access::ComputeShaderReadWrite),
        ]
    }

    fn record(&self, _device: &Device, cmd: vk::CommandBuffer) {
        let e = self.f.targets.extent;
        self.pipeline.bind(cmd, self.set);
        // Pieces within maxComputeWorkGroupCount, each told its first workgroup.
        for piece in self.pipeline.pieces([e.width, e.height]) {
            self.pipeline.push(cmd, &CompositeParams { first_group: piece.first });
            self.pipeline.dispatch(cmd, piece.groups).unwrap_or_else(|e| panic!("{e}"));
        }
    }
}
