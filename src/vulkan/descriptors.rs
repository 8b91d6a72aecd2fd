//! Descriptor pools and sets. A frame allocates its sets from its own small pool and frees the pool
//! with the frame: no long-lived descriptor bookkeeping for a renderer that draws one frame at a time.

use super::device::Device;
use super::memory::{Buffer, Image};
use crate::error::Result;
use ash::vk;
use std::sync::Arc;

pub struct DescriptorPool {
    device: Arc<Device>,
    pool: vk::DescriptorPool,
}

/// What one binding of a set points at.
pub enum Resource<'a> {
    StorageImage(&'a Image),
    StorageBuffer(&'a Buffer),
    /// The first `range` bytes of a buffer as a uniform buffer.
    UniformBuffer(&'a Buffer, vk::DeviceSize),
}

impl DescriptorPool {
    /// A pool for `sets` sets with up to 16 storage images, 16 storage buffers and 4 uniform buffers each.
    pub fn new(device: &Arc<Device>, sets: u32, name: &str) -> Result<Self> {
        let sizes = [
            vk::DescriptorPoolSize { ty: vk::DescriptorType::STORAGE_IMAGE, descriptor_count: 16 * sets },
            vk::DescriptorPoolSize { ty: vk::DescriptorType::STORAGE_BUFFER, descriptor_count: 16 * sets },
            vk::DescriptorPoolSize { ty: vk::DescriptorType::UNIFORM_BUFFER, descriptor_count: 4 * sets },
        ];
        let info = vk::DescriptorPoolCreateInfo::default().max_sets(sets).pool_sizes(&sizes);
        // SAFETY: valid create-info; destroyed in Drop (which frees its sets).
        let pool = unsafe { device.raw.create_descriptor_pool(&info, None) }?;
        device.name(pool, name);
        Ok(DescriptorPool { device: device.clone(), pool })
    }

    /// Allocates one set of `layout` and writes `resources[i]` to binding i.
    pub fn set(&self, layout: vk::DescriptorSetLayout, resources: &[Resource], name: &str) -> Result<vk::DescriptorSet> {
        let layouts = [layout];
        let alloc = vk::DescriptorSetAllocateInfo::default().descriptor_pool(self.pool).set_layouts(&layouts);
        // SAFETY: the pool and layout are live.
        let set = unsafe { self.device.raw.allocate_descriptor_sets(&alloc) }?[0];
        self.device.name(set, name);
        // Storage images are accessed in the GENERAL layout, the only layout that allows storage access.
        let image_infos: Vec<[vk::DescriptorImageInfo; 1]> = resources
            .iter()
            .map(|r| match r {
                Resource::StorageImage(img) => {
                    [vk::DescriptorImageInfo::default().image_view(img.view).image_layout(vk::ImageLayout::GENERAL)]
                }
                Resource::StorageBuffer(_) | Resource::UniformBuffer(..) => [vk::DescriptorImageInfo::default()],
            })
            .collect();
        let buffer_infos: Vec<[vk::DescriptorBufferInfo; 1]> = resources
            .iter()
            .map(|r| match r {
                Resource::StorageBuffer(buf) => [vk::DescriptorBufferInfo::default().buffer(buf.raw).range(vk::WHOLE_SIZE)],
                Resource::UniformBuffer(buf, range) => [vk::DescriptorBufferInfo::default().buffer(buf.raw).range(*range)],
                Resource::StorageImage(_) => [vk::DescriptorBufferInfo::default()],
            })
            .collect();
        let writes: Vec<vk::WriteDescriptorSet> = resources
            .iter()
            .enumerate()
            .map(|(i, r)| {
                let w = vk::WriteDescriptorSet::default().dst_set(set).dst_binding(i as u32);
                match r {
                    Resource::StorageImage(_) => w.descriptor_type(vk::DescriptorType::STORAGE_IMAGE).image_info(&image_infos[i]),
                    Resource::StorageBuffer(_) => {
                        w.descriptor_type(vk::DescriptorType::STORAGE_BUFFER).buffer_info(&buffer_infos[i])
                    }
                    Resource::UniformBuffer(..) => {
                        w.descriptor_type(vk::DescriptorType::UNIFORM_BUFFER).buffer_info(&buffer_infos[i])
                    }
                }
            })
            .collect();
        // SAFETY: the set is freshly allocated and not in use; the infos outlive the call.
        unsafe { self.device.raw.update_descriptor_sets(&writes, &[]) };
        Ok(set)
    }
}

impl Drop for DescriptorPool {
    fn drop(&mut self) {
        // SAFETY: the frame that used these sets has completed.
        unsafe { self.device.raw.destroy_descriptor_pool(self.pool, None) };
    }
}
