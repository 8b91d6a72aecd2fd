//! Readback: copies an image (in TRANSFER_SRC_OPTIMAL) into a host-visible buffer.

use crate::vulkan::{Buffer, Device, Image};
use ash::vk;

pub fn record(device: &Device, cmd: vk::CommandBuffer, image: &Image, buffer: &Buffer) {
    // Tightly packed rows (buffer_row_length 0 = image width).
    let region = vk::BufferImageCopy::default()
        .image_subresource(vk::ImageSubresourceLayers {
            aspect_mask: image.aspect(),
            mip_level: 0,
            base_array_layer: 0,
            layer_count: 1,
        })
        .image_extent(vk::Extent3D { width: image.extent.width, height: image.extent.height, depth: 1 });
    // SAFETY: `cmd` is recording; the buffer holds width × height texels of the image's format.
    unsafe { device.raw.cmd_copy_image_to_buffer(cmd, image.raw, vk::ImageLayout::TRANSFER_SRC_OPTIMAL, buffer.raw, &[region]) };
}
