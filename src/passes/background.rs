//! Background clear: where the lighting pass does not run (outside the lit rectangle the Phong
//! meshes can cover), the lit image is the background — a clear, which costs a memset.

use super::plan::FrameInputs;
use super::Pass;
use crate::vulkan::commands::clear_color_image;
use crate::vulkan::{Access, Device, Image, Use};
use ash::vk;

pub struct BackgroundClear<'f> {
    image: &'f Image,
    color: [f32; 4],
}

impl<'f> BackgroundClear<'f> {
    /// None when the lighting pass covers the whole image (or does not run).
    pub fn new(f: &'f FrameInputs<'f>) -> Option<Self> {
        let plan = f.lighting?;
        (plan.rect != [0, 0, f.view.width, f.view.height])
            .then(|| BackgroundClear { image: &f.targets.output, color: f.constants.background_texel() })
    }
}

impl Pass for BackgroundClear<'_> {
    fn timestamp(&self) -> Option<&'static str> {
        None
    }

    fn uses(&self) -> Vec<Use<'_>> {
        // A transfer write in GENERAL, the layout the lighting pass's storage writes need too: the
        // barrier between them is then a memory dependency without a layout transition.
        vec![Use::image(self.image, Access::ClearGeneral)]
    }

    fn record(&self, device: &Device, cmd: vk::CommandBuffer) {
        clear_color_image(device, cmd, self.image, vk::ImageLayout::GENERAL, self.color);
    }
}
