//! Descriptor sets, written by binding name and checked against what the pipeline's shaders declare.
//!
//! One pool lives as long as the context and is reset at the start of every frame, which frees all
//! of the previous frame's sets at once: no per-set bookkeeping for a renderer that draws one frame
//! at a time. A [`SetWriter`] takes the typed binding constants build.rs generates from the GLSL
//! (`lighting_comp::LIGHTS: StorageBuffer`), so a binding is named where it is bound, and checks
//! each write against the pipeline: the binding exists with that type, a storage image has the
//! format the shader declares, a uniform buffer holds its block, and every declared binding is
//! written exactly once, and that every buffer range fits the device's maxStorageBufferRange or
//! maxUniformBufferRange at an offset aligned as it asks.

use super::device::Device;
use super::memory::{Buffer, BufferRange, Image};
use super::pipeline::Pipeline;
use super::sampler::Sampler;
use crate::error::{Error, Result};
use crate::gpu::reflection::{DescriptorKind, SampledImage, SampledImages, StorageBuffer, StorageImage, UniformBuffer};
use ash::vk;
use std::cell::RefCell;
use std::sync::Arc;

/// Allocating a set needs the pool externally synchronised, and [`SetWriter::write`] allocates
/// through a shared reference: so a pool is `Send` but not `Sync` (its `RefCell`), and one frame at
/// a time uses it (the context keeps it behind its frame mutex). A frame that needs more sets than
/// one VkDescriptorPool holds (a scene split into storage windows) gets another.
pub struct DescriptorPool {
    device: Arc<Device>,
    pools: RefCell<Vec<vk::DescriptorPool>>,
    sets: u32,
    name: String,
}

impl DescriptorPool {
    /// A pool for `sets` sets at a time with up to 16 storage images, 16 storage buffers and 4
    /// uniform buffers each, and texture arrays in up to 4 of them; more pools of that size are
    /// added when a frame needs them.
    pub fn new(device: &Arc<Device>, sets: u32, name: &str) -> Result<Self> {
        let pool = DescriptorPool { device: device.clone(), pools: RefCell::new(Vec::new()), sets, name: name.to_string() };
        pool.grow()?;
        Ok(pool)
    }

    /// Adds a pool.
    fn grow(&self) -> Result<vk::DescriptorPool> {
        let sets = self.sets;
        let sizes = [
            vk::DescriptorPoolSize { ty: vk::DescriptorType::STORAGE_IMAGE, descriptor_count: 16 * sets },
            vk::DescriptorPoolSize { ty: vk::DescriptorType::STORAGE_BUFFER, descriptor_count: 16 * sets },
            vk::DescriptorPoolSize { ty: vk::DescriptorType::UNIFORM_BUFFER, descriptor_count: 4 * sets },
            vk::DescriptorPoolSize { ty: vk::DescriptorType::SAMPLED_IMAGE, descriptor_count: 4 * sets },
            vk::DescriptorPoolSize {
                ty: vk::DescriptorType::COMBINED_IMAGE_SAMPLER,
                descriptor_count: 4 * crate::gpu::interface::MAX_TEXTURES,
            },
        ];
        let info = vk::DescriptorPoolCreateInfo::default().max_sets(sets).pool_sizes(&sizes);
        let device = &self.device;
        // SAFETY: valid create-info; destroyed in Drop (which frees its sets).
        let pool = device.create("vkCreateDescriptorPool", || unsafe { device.raw.create_descriptor_pool(&info, None) })?;
        device.name(pool, &self.name);
        self.pools.borrow_mut().push(pool);
        Ok(pool)
    }

    /// A set of `layout` from the last pool, or from a new one when that is full.
    fn allocate(&self, layout: vk::DescriptorSetLayout) -> Result<vk::DescriptorSet> {
        let device = &self.device;
        let layouts = [layout];
        let last = *self.pools.borrow().last().expect("a pool is made in new()");
        let try_in = |pool| {
            let alloc = vk::DescriptorSetAllocateInfo::default().descriptor_pool(pool).set_layouts(&layouts);
            // SAFETY: the pool and layout are live; the pool is reset only between frames.
            device.create("vkAllocateDescriptorSets", || unsafe { device.raw.allocate_descriptor_sets(&alloc) })
        };
        match try_in(last) {
            Err(Error::Vk { result: vk::Result::ERROR_OUT_OF_POOL_MEMORY | vk::Result::ERROR_FRAGMENTED_POOL, .. }) => {
                Ok(try_in(self.grow()?)?[0])
            }
            other => Ok(other?[0]),
        }
    }

    /// Frees every set allocated from the pools. `&mut self`: pools need external synchronisation.
    pub fn reset(&mut self) -> Result<()> {
        for &pool in self.pools.get_mut().iter() {
            // SAFETY: the frame that used the sets has completed (its fence was waited on).
            let reset = unsafe { self.device.raw.reset_descriptor_pool(pool, vk::DescriptorPoolResetFlags::empty()) };
            self.device.vk("vkResetDescriptorPool", reset)?;
        }
        Ok(())
    }

    /// Starts a set for `pipeline`'s layout.
    pub fn set<'a>(&'a self, pipeline: &'a Pipeline) -> SetWriter<'a> {
        SetWriter { pool: self, pipeline, writes: Vec::new(), error: None }
    }
}

impl Drop for DescriptorPool {
    fn drop(&mut self) {
        if self.device.hung() {
            return;
        }
        for &pool in self.pools.get_mut().iter() {
            // SAFETY: the last frame that used these sets has completed.
            unsafe { self.device.raw.destroy_descriptor_pool(pool, None) };
        }
    }
}

enum Descriptor {
    Image(vk::ImageView),
    /// Views and samplers of a texture array, sampled in SHADER_READ_ONLY_OPTIMAL.
    Textures(Vec<(vk::ImageView, vk::Sampler)>),
    /// Buffer, offset, range.
    Buffer(vk::Buffer, vk::DeviceSize, vk::DeviceSize),
}

/// The descriptors of one set, collected by binding and written together by [`SetWriter::write`].
pub struct SetWriter<'a> {
    pool: &'a DescriptorPool,
    pipeline: &'a Pipeline,
    writes: Vec<(u32, DescriptorKind, Descriptor)>,
    /// The first mistake, reported by `write`.
    error: Option<Mistake>,
}

/// What is wrong with a write.
enum Mistake {
    /// The pass and its shaders disagree: a bug.
    Bug(String),
    /// The device cannot bind the range (a limit).
    Limit(String),
}

impl<'a> SetWriter<'a> {
    fn add(
        mut self,
        binding: u32,
        kind: DescriptorKind,
        what: &str,
        check: impl FnOnce(&crate::gpu::reflection::BindingInfo) -> Option<Mistake>,
        d: Descriptor,
    ) -> Self {
        if self.error.is_some() {
            return self;
        }
        let declared = self.pipeline.bindings.iter().find(|(b, _)| b.binding == binding).map(|(b, _)| b);
        self.error = match declared {
            None => Some(Mistake::Bug(format!("its shaders declare no binding {binding} (for {what})"))),
            Some(b) if b.kind != kind => {
                Some(Mistake::Bug(format!("binding {binding} `{}` is a {:?}, not a {kind:?} ({what})", b.name, b.kind)))
            }
            Some(_) if self.writes.iter().any(|(n, _, _)| *n == binding) => {
                Some(Mistake::Bug(format!("binding {binding} written twice ({what})")))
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
                (b.image_format != Some(format)).then(|| {
                    Mistake::Bug(format!("`{}` is declared {:?}, the image {what} is {format:?}", b.name, b.image_format))
                })
            },
            Descriptor::Image(image.view),
        )
    }

    pub fn storage_buffer<'b>(self, binding: StorageBuffer, buffer: impl Into<BufferRange<'b>>) -> Self {
        let range = buffer.into();
        let d = Descriptor::Buffer(range.buffer.raw, range.offset, range.bytes);
        let limits = self.pool.device.capabilities.limits;
        let (bytes, offset, name) = (range.len(), range.offset, range.buffer.name.clone());
        let check = move |b: &crate::gpu::reflection::BindingInfo| {
            if bytes > limits.max_storage_buffer_range as u64 {
                Some(Mistake::Limit(format!(
                    "`{}` binds {bytes} bytes of {name}, the device binds at most {} per storage buffer \
                     (maxStorageBufferRange)",
                    b.name, limits.max_storage_buffer_range
                )))
            } else if offset % limits.min_storage_buffer_offset_alignment.max(1) != 0 {
                Some(Mistake::Bug(format!(
                    "`{}` binds {name} from offset {offset}, not a multiple of minStorageBufferOffsetAlignment",
                    b.name
                )))
            } else {
                None
            }
        };
        self.add(binding.binding, DescriptorKind::StorageBuffer, &range.buffer.name.clone(), check, d)
    }

    /// A texture array: exactly as many (image, sampler) pairs as the shader's array holds.
    pub fn sampled_images(self, binding: SampledImages, textures: &[(&Image, &Sampler)]) -> Self {
        let given = textures.len();
        let check = move |b: &crate::gpu::reflection::BindingInfo| {
            (given != b.count as usize)
                .then(|| Mistake::Bug(format!("`{}` holds {} textures, {given} were given", b.name, b.count)))
        };
        let d = Descriptor::Textures(textures.iter().map(|(image, sampler)| (image.view, sampler.raw)).collect());
        self.add(binding.binding, DescriptorKind::SampledImages, "textures", check, d)
    }

    /// `image` as a sampled image read with texelFetch (no sampler), in GENERAL.
    pub fn sampled_image(self, binding: SampledImage, image: &Image) -> Self {
        self.add(binding.binding, DescriptorKind::SampledImage, &image.name.clone(), |_| None, Descriptor::Image(image.view))
    }

    /// The first `binding.bytes` bytes of `buffer`: the uniform block's size, as the shader declares it.
    pub fn uniform_buffer(self, binding: UniformBuffer, buffer: &Buffer) -> Self {
        let (size, bytes) = (buffer.size, binding.bytes as vk::DeviceSize);
        let name = buffer.name.clone();
        let max = self.pool.device.capabilities.limits.max_uniform_buffer_range as vk::DeviceSize;
        let check = move |b: &crate::gpu::reflection::BindingInfo| {
            if size < bytes {
                Some(Mistake::Bug(format!("`{}` is a {bytes}-byte block, {name} holds {size} bytes", b.name)))
            } else if bytes > max {
                Some(Mistake::Limit(format!(
                    "`{}` is a {bytes}-byte block, the device binds at most {max} (maxUniformBufferRange)",
                    b.name
                )))
            } else {
                None
            }
        };
        self.add(
            binding.binding,
            DescriptorKind::UniformBuffer,
            &buffer.name.clone(),
            check,
            Descriptor::Buffer(buffer.raw, 0, bytes),
        )
    }

    /// Allocates the set and writes every descriptor; fails if any write was wrong or any binding the
    /// shaders declare was left out.
    pub fn write(self, name: &str) -> Result<vk::DescriptorSet> {
        let p = self.pipeline;
        let missing = p.bindings.iter().find(|(b, _)| !self.writes.iter().any(|(n, _, _)| *n == b.binding));
        let missing = missing.map(|(b, _)| Mistake::Bug(format!("binding {} `{}` was not written", b.binding, b.name)));
        match self.error.or(missing) {
            Some(Mistake::Bug(error)) => return Err(Error::Internal(format!("descriptor set {name} for {}: {error}", p.name))),
            Some(Mistake::Limit(error)) => {
                return Err(Error::Unsupported(format!("descriptor set {name} for {}: {error}", p.name)))
            }
            None => {}
        }
        let device = &self.pool.device;
        let set = self.pool.allocate(p.set_layout)?;
        device.name(set, name);
        // Storage images are accessed in the GENERAL layout, the only layout that allows storage access.
        // Textures are sampled in SHADER_READ_ONLY_OPTIMAL, where their upload left them.
        let infos: Vec<(Vec<vk::DescriptorImageInfo>, vk::DescriptorBufferInfo)> = self
            .writes
            .iter()
            .map(|(_, _, d)| match d {
                Descriptor::Image(view) => (
                    vec![vk::DescriptorImageInfo::default().image_view(*view).image_layout(vk::ImageLayout::GENERAL)],
                    Default::default(),
                ),
                Descriptor::Textures(textures) => (
                    textures
                        .iter()
                        .map(|&(view, sampler)| {
                            vk::DescriptorImageInfo::default()
                                .image_view(view)
                                .sampler(sampler)
                                .image_layout(vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL)
                        })
                        .collect(),
                    Default::default(),
                ),
                Descriptor::Buffer(buffer, offset, range) => {
                    (Vec::new(), vk::DescriptorBufferInfo::default().buffer(*buffer).offset(*offset).range(*range))
                }
            })
            .collect();
        let writes: Vec<vk::WriteDescriptorSet> = self
            .writes
            .iter()
            .zip(&infos)
            .map(|((binding, kind, d), (images, buffer))| {
                let w = vk::WriteDescriptorSet::default().dst_set(set).dst_binding(*binding).descriptor_type(kind.vk());
                match d {
                    Descriptor::Image(_) | Descriptor::Textures(_) => w.image_info(images),
                    Descriptor::Buffer(..) => w.buffer_info(std::slice::from_ref(buffer)),
                }
            })
            .collect();
        // SAFETY: the set is freshly allocated and not in use; the infos outlive the call.
        unsafe { device.raw.update_descriptor_sets(&writes, &[]) };
        Ok(set)
    }
}
