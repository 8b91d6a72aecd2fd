//! Descriptor sets, written by binding name and checked against what the pipeline's shaders declare.
//!
//! The frame's sets come from a [`DescriptorPool`] that lives as long as the context and is reset
//! at the start of every frame, which frees all of the previous frame's sets at once: no per-set
//! bookkeeping for a renderer that draws one frame at a time. A [`SetWriter`] takes the typed
//! binding constants build.rs generates from the GLSL (`lighting_comp::LIGHTS: StorageBuffer`), so
//! a binding is named where it is bound, and checks each write against the pipeline: the binding
//! exists with that type, a storage image has the format the shader declares, a uniform buffer
//! holds its block, and every declared binding is written exactly once, and that every buffer range
//! fits the device's maxStorageBufferRange or maxUniformBufferRange at an offset aligned as it asks.

use super::device::Device;
use super::memory::{Buffer, BufferRange, Image};
use super::pipeline::Pipeline;
use super::sampler::Sampler;
use crate::error::{Error, Result};
use crate::gpu::reflection::{
    BindingInfo, DescriptorKind, SampledImage, SampledImages, StorageBuffer, StorageImage, UniformBuffer,
};
use ash::vk;
use std::cell::RefCell;
use std::sync::Arc;

/// The descriptor types the engine's shaders declare, in [`PoolCounts::descriptors`] order.
const KINDS: [DescriptorKind; 5] = [
    DescriptorKind::StorageImage,
    DescriptorKind::StorageBuffer,
    DescriptorKind::UniformBuffer,
    DescriptorKind::SampledImages,
    DescriptorKind::SampledImage,
];

/// Sets, and descriptors of each type: what a set layout takes from a pool, what a pool holds
/// (its VkDescriptorPoolCreateInfo's maxSets and pool sizes), or what a frame took.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct PoolCounts {
    pub sets: u32,
    /// Descriptors of each type in `KINDS` order (an array of N textures counts N).
    pub descriptors: [u32; 5],
}

impl PoolCounts {
    /// What one set of `pipeline`'s layout takes.
    pub fn of(pipeline: &Pipeline) -> Self {
        Self::of_set(pipeline.bindings.iter().map(|(b, _)| b))
    }

    /// What one set of a layout with `bindings` takes: a set, and each binding's descriptorCount
    /// of its type.
    pub fn of_set<'b>(bindings: impl IntoIterator<Item = &'b BindingInfo>) -> Self {
        let mut counts = PoolCounts { sets: 1, descriptors: [0; 5] };
        for b in bindings {
            let kind = KINDS.iter().position(|&k| k == b.kind).expect("KINDS lists every DescriptorKind");
            counts.descriptors[kind] += b.count;
        }
        counts
    }

    fn zip(self, other: Self, f: impl Fn(u32, u32) -> u32) -> Self {
        PoolCounts {
            sets: f(self.sets, other.sets),
            descriptors: std::array::from_fn(|i| f(self.descriptors[i], other.descriptors[i])),
        }
    }

    fn plus(self, other: Self) -> Self {
        self.zip(other, u32::saturating_add)
    }

    /// The larger of the two, count by count.
    fn max(self, other: Self) -> Self {
        self.zip(other, u32::max)
    }

    /// Every count rounded up to a power of two (0 stays 0): growth by doubling, so that a frame
    /// that needs a little more than the last one does not make a pool each time.
    fn rounded_up(self) -> Self {
        let up = |n: u32| if n == 0 { 0 } else { n.checked_next_power_of_two().unwrap_or(n) };
        PoolCounts { sets: up(self.sets), descriptors: self.descriptors.map(up) }
    }

    /// Whether `self` fits in `capacity`: no more sets than its maxSets and no more descriptors of
    /// any type than its pool size of that type.
    fn within(self, capacity: Self) -> bool {
        self.sets <= capacity.sets && self.descriptors.iter().zip(capacity.descriptors).all(|(&n, most)| n <= most)
    }

    /// The pool sizes: one per type with any descriptors (a VkDescriptorPoolSize's descriptorCount
    /// must be greater than 0, VUID-VkDescriptorPoolSize-descriptorCount-00302).
    fn pool_sizes(self) -> Vec<vk::DescriptorPoolSize> {
        KINDS
            .iter()
            .zip(self.descriptors)
            .filter(|(_, n)| *n > 0)
            .map(|(k, n)| vk::DescriptorPoolSize { ty: k.vk(), descriptor_count: n })
            .collect()
    }
}

/// One VkDescriptorPool: what it was made to hold, and what the sets allocated from it since its
/// last reset take of that.
#[derive(Clone, Copy, Debug)]
struct Space {
    capacity: PoolCounts,
    used: PoolCounts,
}

impl Space {
    /// Whether a set taking `need` may be allocated from this pool. The answer is a strict
    /// driver's: a set beyond maxSets, or descriptors of a type beyond the pool's size for it, is
    /// VK_ERROR_OUT_OF_POOL_MEMORY (vkAllocateDescriptorSets). Some drivers (lavapipe) allocate
    /// beyond; the engine never asks them to, so every device sees the same allocations.
    fn fits(&self, need: PoolCounts) -> bool {
        self.used.plus(need).within(self.capacity)
    }
}

/// The first of `spaces` a set taking `need` fits in, if any.
fn place(spaces: impl IntoIterator<Item = Space>, need: PoolCounts) -> Option<usize> {
    spaces.into_iter().position(|s| s.fits(need))
}

/// The sets of a frame, from as many VkDescriptorPools as it needs.
///
/// Allocating a set needs the pool externally synchronised, and [`SetWriter::write`] allocates
/// through a shared reference: so a pool is `Send` but not `Sync` (its `RefCell`), and one frame at
/// a time uses it (the context keeps it behind its frame mutex).
///
/// Each VkDescriptorPool's sets and descriptors are counted here, by type, from the set layouts'
/// bindings, and a set goes to the first pool with room for it: a frame that needs more than the
/// pools hold (a scene split into storage windows, many textured draws) gets a new pool, twice the
/// size of the largest frame before. At the next reset the pools are replaced by one sized for the
/// most any frame has taken (rounded up to powers of two), so that frames like the ones before take
/// their sets from one pool.
pub struct DescriptorPool {
    device: Arc<Device>,
    pools: RefCell<Vec<(vk::DescriptorPool, Space)>>,
    /// What this frame's sets take, over every pool (since the last reset).
    frame: RefCell<PoolCounts>,
    /// The most any frame took (count by count), frames before the last reset.
    peak: PoolCounts,
    name: String,
}

impl DescriptorPool {
    /// A pool holding `initial` (at least one set's worth of descriptors of each type the frame
    /// will allocate is best; others come as needed).
    pub fn new(device: &Arc<Device>, initial: PoolCounts, name: &str) -> Result<Self> {
        let mut pool = DescriptorPool {
            device: device.clone(),
            pools: RefCell::new(Vec::new()),
            frame: RefCell::new(PoolCounts::default()),
            peak: initial,
            name: name.to_string(),
        };
        let first = pool.create(initial)?;
        pool.pools.get_mut().push(first);
        Ok(pool)
    }

    /// How many VkDescriptorPools hold the sets: 1 once frames take no more than one frame before
    /// them did; one more for each time a frame outgrew them, until the next reset.
    pub fn pool_count(&self) -> usize {
        self.pools.borrow().len()
    }

    /// A VkDescriptorPool holding `capacity`.
    fn create(&self, capacity: PoolCounts) -> Result<(vk::DescriptorPool, Space)> {
        // maxSets must be greater than 0 (VUID-VkDescriptorPoolCreateInfo-descriptorPoolOverallocation-09227).
        let capacity = PoolCounts { sets: capacity.sets.max(1), ..capacity };
        let sizes = capacity.pool_sizes();
        let info = vk::DescriptorPoolCreateInfo::default().max_sets(capacity.sets).pool_sizes(&sizes);
        let device = &self.device;
        // SAFETY: valid create-info; destroyed in Drop or in reset (which free its sets).
        let pool = device.create("vkCreateDescriptorPool", || unsafe { device.raw.create_descriptor_pool(&info, None) })?;
        device.name(pool, &self.name);
        Ok((pool, Space { capacity, used: PoolCounts::default() }))
    }

    /// A set of `layout`, which takes `need`, from the first pool with room for it, or from a new one.
    fn allocate(&self, layout: vk::DescriptorSetLayout, need: PoolCounts) -> Result<vk::DescriptorSet> {
        let device = &self.device;
        let layouts = [layout];
        let mut pools = self.pools.borrow_mut();
        let allocate_from = |pool: vk::DescriptorPool| {
            let alloc = vk::DescriptorSetAllocateInfo::default().descriptor_pool(pool).set_layouts(&layouts);
            // SAFETY: the pool and layout are live; the pool is reset only between frames.
            device.create("vkAllocateDescriptorSets", || unsafe { device.raw.allocate_descriptor_sets(&alloc) })
        };
        let at = match place(pools.iter().map(|(_, s)| *s), need) {
            Some(at) => at,
            None => {
                // Twice the most a frame took before, and at least all this frame took so far with
                // the set: the rest of a frame up to twice the largest before goes there too.
                let capacity = self.frame.borrow().plus(need).max(self.peak.plus(self.peak)).rounded_up();
                pools.push(self.create(capacity)?);
                pools.len() - 1
            }
        };
        let (pool, space) = &mut pools[at];
        let set = allocate_from(*pool)?[0];
        space.used = space.used.plus(need);
        let mut frame = self.frame.borrow_mut();
        *frame = frame.plus(need);
        Ok(set)
    }

    /// Frees every set allocated from the pools; where a frame needed more than one pool, they
    /// become one that holds the most a frame took. `&mut self`: pools need external
    /// synchronisation.
    pub fn reset(&mut self) -> Result<()> {
        let frame = std::mem::take(self.frame.get_mut());
        self.peak = self.peak.max(frame);
        let pools = self.pools.get_mut();
        if pools.len() > 1 {
            for (pool, _) in pools.drain(..) {
                // SAFETY: the frame that used the sets has completed (its fence was waited on), and
                // no set of this pool is used after.
                unsafe { self.device.raw.destroy_descriptor_pool(pool, None) };
            }
            let one = self.create(self.peak.rounded_up())?;
            self.pools.get_mut().push(one);
            return Ok(());
        }
        for (pool, space) in pools.iter_mut() {
            // SAFETY: the frame that used the sets has completed (its fence was waited on).
            let reset = unsafe { self.device.raw.reset_descriptor_pool(*pool, vk::DescriptorPoolResetFlags::empty()) };
            self.device.vk("vkResetDescriptorPool", reset)?;
            space.used = PoolCounts::default();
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
        for &(pool, _) in self.pools.get_mut().iter() {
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
        check: impl FnOnce(&BindingInfo) -> Option<Mistake>,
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
        let check = move |b: &BindingInfo| {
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
        let check = move |b: &BindingInfo| {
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
        let check = move |b: &BindingInfo| {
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
                // The set's name, not the pipeline's (whose key lists its variant's internals).
                return Err(Error::Unsupported(format!("{name}: {error}")));
            }
            None => {}
        }
        let device = &self.pool.device;
        let set = self.pool.allocate(p.set_layout, PoolCounts::of(p))?;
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

#[cfg(test)]
mod tests {
    use super::*;

    fn binding(binding: u32, kind: DescriptorKind, count: u32) -> BindingInfo {
        BindingInfo { binding, kind, name: "b", image_format: None, uniform_bytes: None, count }
    }

    /// A set of two storage buffers and an array of 16 textures.
    fn textured() -> PoolCounts {
        PoolCounts::of_set(&[
            binding(0, DescriptorKind::StorageBuffer, 1),
            binding(1, DescriptorKind::StorageBuffer, 1),
            binding(2, DescriptorKind::SampledImages, 16),
        ])
    }

    #[test]
    fn a_set_takes_one_set_and_each_bindings_count_of_its_type() {
        assert_eq!(textured(), PoolCounts { sets: 1, descriptors: [0, 2, 0, 16, 0] });
    }

    #[test]
    fn a_set_whose_samplers_exceed_a_pools_remaining_count_goes_to_another_pool() {
        let capacity = PoolCounts { sets: 8, descriptors: [8, 8, 8, 24, 0] };
        // Sets and buffers to spare, but 8 of its 24 samplers left: a 16-texture set does not fit.
        let first = Space { capacity, used: PoolCounts { sets: 1, descriptors: [0, 2, 0, 16, 0] } };
        let second = Space { capacity, used: PoolCounts::default() };
        assert!(!first.fits(textured()));
        assert_eq!(place([first, second], textured()), Some(1));
        // One with no samplers still fits the first.
        let buffers = PoolCounts::of_set(&[binding(0, DescriptorKind::StorageBuffer, 1)]);
        assert_eq!(place([first, second], buffers), Some(0));
        // Exactly full is allowed; one more is not (then a new pool is made).
        let full = Space { capacity, used: PoolCounts { sets: 7, descriptors: [0, 6, 0, 8, 0] } };
        assert!(full.fits(textured()));
        assert_eq!(place([first, Space { used: capacity, ..second }], textured()), None);
    }

    #[test]
    fn a_pool_at_its_max_sets_takes_no_set_even_without_descriptors() {
        let capacity = PoolCounts { sets: 2, descriptors: [4, 4, 4, 4, 0] };
        let space = Space { capacity, used: PoolCounts { sets: 2, descriptors: [0; 5] } };
        assert!(!space.fits(PoolCounts::of_set(&[])));
    }

    #[test]
    fn growth_rounds_up_to_powers_of_two_and_pool_sizes_leave_out_empty_types() {
        let counts = PoolCounts { sets: 5, descriptors: [0, 9, 1, 80, 0] };
        assert_eq!(counts.rounded_up(), PoolCounts { sets: 8, descriptors: [0, 16, 1, 128, 0] });
        let sizes: Vec<_> = counts.pool_sizes().iter().map(|s| (s.ty, s.descriptor_count)).collect();
        use vk::DescriptorType as T;
        assert_eq!(sizes, [(T::STORAGE_BUFFER, 9), (T::UNIFORM_BUFFER, 1), (T::COMBINED_IMAGE_SAMPLER, 80)]);
    }
}
