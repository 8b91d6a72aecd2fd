//! Descriptor sets, written by binding name and checked against what the pipeline's shaders declare.
//!
//! One pool lives as long as the context and is reset at the start of every frame, which frees all
//! of the previous frame's sets at once: no per-set bookkeeping for a renderer that draws one frame
//! at a time. A [`SetWriter`] takes the typed binding constants build.rs generates from the GLSL
//! (`lighting_comp::LIGHTS: StorageBuffer`), so a binding is named where it is bound, and checks
//! each write against the pipeline: the binding exists with that type, a storage image has the
//! format the shader declares, a uniform buffer holds its block, and every declared binding is
//! written exactly once.

use super::device::Device;
use super::memory::{Buffer, BufferRange, Image};
use super::pipeline::Pipeline;
use crate::error::{Error, Result};
use crate::gpu::reflection::{DescriptorKind, StorageBuffer, StorageImage, UniformBuffer};
use ash::vk;
use std::sync::Arc;

pub struct DescriptorPool {
    device: Arc<Device>,
    pool: vk::DescriptorPool,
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

    /// Frees every set allocated from the pool. `&mut self`: the pool needs external synchronisation.
    pub fn reset(&mut self) -> Result<()> {
        // SAFETY: the frame that used the sets has completed (its fence was waited on).
        unsafe { self.device.raw.reset_descriptor_pool(self.pool, vk::DescriptorPoolResetFlags::empty()) }?;
        Ok(())
    }

    /// Starts a set for `pipeline`'s layout.
    pub fn set<'a>(&'a self, pipeline: &'a Pipeline) -> SetWriter<'a> {
        SetWriter { pool: self, pipeline, writes: Vec::new(), error: None }
    }
}

impl Drop for DescriptorPool {
    fn drop(&mut self) {
        // SAFETY: the last frame that used these sets has completed.
        unsafe { self.device.raw.destroy_descriptor_pool(self.pool, None) };
    }
}

enum Descriptor {
    Image(vk::ImageView),
    Buffer(vk::Buffer, vk::DeviceSize),
}

/// The descriptors of one set, collected by binding and written together by [`SetWriter::write`].
pub struct SetWriter<'a> {
    pool: &'a DescriptorPool,
    pipeline: &'a Pipeline,
    writes: Vec<(u32, DescriptorKind, Descriptor)>,
    /// The first mistake, reported by `write`.
    error: Option<String>,
}

impl<'a> SetWriter<'a> {
    fn add(
        mut self,
        binding: u32,
        kind: DescriptorKind,
        what: &str,
        check: impl FnOnce(&crate::gpu::reflection::BindingInfo) -> Option<String>,
        d: Descriptor,
    ) -> Self {
        if self.error.is_some() {
            return self;
        }
        let declared = self.pipeline.bindings.iter().find(|(b, _)| b.binding == binding).map(|(b, _)| b);
        self.error = match declared {
            None => Some(format!("its shaders declare no binding {binding} (for {what})")),
            Some(b) if b.kind != kind => {
                Some(format!("binding {binding} `{}` is a {:?}, not a {kind:?} ({what})", b.name, b.kind))
            }
            Some(_) if self.writes.iter().any(|(n, _, _)| *n == binding) => {
                Some(format!("binding {binding} written twice ({what})"))
            }
            Some(b) => check(b),
        };
        self.writes.push((binding, kind, d));
        self
    }

    pub fn storage_image(self, binding: StorageImage, image: &Image) -> Self {
        let format = image.format;
        let what = image.name.clone();
        self.add(
            binding.binding,
            DescriptorKind::StorageImage,
            &what,
            |b| {
                (b.image_format != Some(format))
                    .then(|| format!("`{}` is declared {:?}, the image {what} is {format:?}", b.name, b.image_format))
            },
            Descriptor::Image(image.view),
        )
    }

    pub fn storage_buffer<'b>(self, binding: StorageBuffer, buffer: impl Into<BufferRange<'b>>) -> Self {
        let range = buffer.into();
        let d = Descriptor::Buffer(range.buffer.raw, range.bytes);
        self.add(binding.binding, DescriptorKind::StorageBuffer, &range.buffer.name.clone(), |_| None, d)
    }

    /// The first `binding.bytes` bytes of `buffer`: the uniform block's size, as the shader declares it.
    pub fn uniform_buffer(self, binding: UniformBuffer, buffer: &Buffer) -> Self {
        let (size, bytes) = (buffer.size, binding.bytes as vk::DeviceSize);
        let name = buffer.name.clone();
        let check = move |b: &crate::gpu::reflection::BindingInfo| {
            (size < bytes).then(|| format!("`{}` is a {bytes}-byte block, {name} holds {size} bytes", b.name))
        };
        self.add(
            binding.binding,
            DescriptorKind::UniformBuffer,
            &buffer.name.clone(),
            check,
            Descriptor::Buffer(buffer.raw, bytes),
        )
    }

    /// Allocates the set and writes every descriptor; fails if any write was wrong or any binding the
    /// shaders declare was left out.
    pub fn write(self, name: &str) -> Result<vk::DescriptorSet> {
        let p = self.pipeline;
        let missing = p.bindings.iter().find(|(b, _)| !self.writes.iter().any(|(n, _, _)| *n == b.binding));
        if let Some(error) =
            self.error.or_else(|| missing.map(|(b, _)| format!("binding {} `{}` was not written", b.binding, b.name)))
        {
            return Err(Error::Vulkan(format!("descriptor set {name} for {}: {error}", p.name)));
        }
        let device = &self.pool.device;
        let layouts = [p.set_layout];
        let alloc = vk::DescriptorSetAllocateInfo::default().descriptor_pool(self.pool.pool).set_layouts(&layouts);
        // SAFETY: the pool and layout are live; the pool is reset only between frames.
        let set = unsafe { device.raw.allocate_descriptor_sets(&alloc) }?[0];
        device.name(set, name);
        // Storage images are accessed in the GENERAL layout, the only layout that allows storage access.
        let infos: Vec<(vk::DescriptorImageInfo, vk::DescriptorBufferInfo)> = self
            .writes
            .iter()
            .map(|(_, _, d)| match *d {
                Descriptor::Image(view) => (
                    vk::DescriptorImageInfo::default().image_view(view).image_layout(vk::ImageLayout::GENERAL),
                    Default::default(),
                ),
                Descriptor::Buffer(buffer, range) => {
                    (Default::default(), vk::DescriptorBufferInfo::default().buffer(buffer).range(range))
                }
            })
            .collect();
        let writes: Vec<vk::WriteDescriptorSet> = self
            .writes
            .iter()
            .zip(&infos)
            .map(|((binding, kind, d), (image, buffer))| {
                let w = vk::WriteDescriptorSet::default().dst_set(set).dst_binding(*binding).descriptor_type(kind.vk());
                match d {
                    Descriptor::Image(_) => w.image_info(std::slice::from_ref(image)),
                    Descriptor::Buffer(..) => w.buffer_info(std::slice::from_ref(buffer)),
                }
            })
            .collect();
        // SAFETY: the set is freshly allocated and not in use; the infos outlive the call.
        unsafe { device.raw.update_descriptor_sets(&writes, &[]) };
        Ok(set)
    }
}
