//! Shader modules and pipelines, built from what the shaders declare.
//!
//! A pipeline's descriptor-set layout, push-constant range and vertex input come from the
//! reflection of its shader variants (src/gpu/reflection.rs), never from a hand-written list: a
//! binding the GLSL declares is in the layout, with the stages that declare it. Specialisation values
//! are checked against the constants the shaders declare, and a compute pipeline records its
//! workgroup size, so a dispatch is sized from the pipeline it runs.
//!
//! [`Pipelines`] keeps every pipeline made so far, by name, for the life of the context, and creates
//! them through one VkPipelineCache (src/vulkan/pipeline_cache.rs).

use super::device::Device;
use super::pipeline_cache::PipelineCache;
use super::valid_usage::{self, LayoutBinding};
use crate::error::{Error, Result};
use crate::gpu::reflection::{BindingInfo, ShaderVariant, SpecId, WorkgroupDim};
use ash::vk;
use std::collections::HashMap;
use std::sync::{Arc, Mutex};

pub struct ShaderModule {
    device: Arc<Device>,
    pub raw: vk::ShaderModule,
}

impl ShaderModule {
    pub fn new(device: &Arc<Device>, spirv: &[u8], name: &str) -> Result<Self> {
        let words = ash::util::read_spv(&mut std::io::Cursor::new(spirv))
            .map_err(|e| Error::Internal(format!("embedded SPIR-V {name} is malformed: {e}")))?;
        let info = vk::ShaderModuleCreateInfo::default().code(&words);
        // SAFETY: `words` is SPIR-V produced by shaderc at build time.
        let raw = device.create("vkCreateShaderModule", || unsafe { device.raw.create_shader_module(&info, None) })?;
        device.name(raw, name);
        Ok(ShaderModule { device: device.clone(), raw })
    }
}

impl Drop for ShaderModule {
    fn drop(&mut self) {
        // SAFETY: pipelines made from the module do not need it after creation.
        unsafe { self.device.raw.destroy_shader_module(self.raw, None) };
    }
}

/// How the scene's vertex buffer is laid out: the stride and, by name, each attribute's offset and
/// format. A vertex shader's input `in_NAME` reads the attribute `NAME`.
/// A vertex attribute: its name (a shader's `in_NAME`), offset in the vertex and format.
pub type VertexAttribute = (&'static str, u32, vk::Format);

pub struct VertexLayout {
    /// The vertex buffers, at bindings 0, 1, …: each one's stride and its attributes.
    pub buffers: &'static [(u32, &'static [VertexAttribute])],
}

/// The fixed-function state of illume's graphics pipelines, which differ only in their targets and
/// in how fragments combine with what the targets hold.
pub struct GraphicsTargets<'a> {
    pub color_formats: &'a [vk::Format],
    pub depth_format: vk::Format,
    pub blending: Blending,
}

/// How a fragment combines with the colour already in the attachment, and what it does to depth.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Blending {
    /// It replaces it, and writes depth.
    Opaque,
    /// It replaces it where its depth equals the stored depth, which it does not write: a second
    /// draw of the geometry an earlier `Opaque` draw wrote depth for (the same vertex shader
    /// arithmetic, its clip position `precise`) reaches exactly the fragments that draw kept.
    OpaqueAtEqualDepth,
    /// Porter–Duff "over" with straight alpha, c = α·src + (1 − α)·dst, a = α + (1 − α)·dst.a,
    /// depth-tested but not written, so that surfaces behind, drawn later, are not hidden
    /// (back-to-front order is the caller's).
    Over,
    /// "Over" into a layer of its own, cleared to (0, 0, 0, 1) and composited over the image
    /// later: the colour accumulates as `Over`'s does, c = α·src + (1 − α)·c, and alpha keeps what
    /// shows through, t = (1 − α)·t; then image = c + t·image (for a target whose format cannot
    /// blend). Depth as `Over`.
    OverLayer,
}

/// A pipeline with its own layout (one descriptor-set layout and one push-constant range).
pub struct Pipeline {
    device: Arc<Device>,
    pub raw: vk::Pipeline,
    pub layout: vk::PipelineLayout,
    pub set_layout: vk::DescriptorSetLayout,
    pub bind_point: vk::PipelineBindPoint,
    pub name: String,
    /// Every binding its shaders declare, with the stages that declare it.
    pub bindings: Bindings,
    /// The push-constant block's size and the stages that declare it.
    push_constants: PushRange,
    /// A compute pipeline's workgroup size: the shader's literal sizes or the specialisation values
    /// given for them.
    pub workgroup: [u32; 3],
}

/// A pipeline's bindings, each with the stages that declare it.
type Bindings = Vec<(BindingInfo, vk::ShaderStageFlags)>;
/// A push-constant range: its bytes (0: none) and stages.
type PushRange = (u32, vk::ShaderStageFlags);

/// The bindings and push constants of `stages`, merged: one entry per binding, its stages or-ed.
fn interface(stages: &[&ShaderVariant], name: &str) -> Result<(Bindings, PushRange)> {
    let mut bindings: Vec<(BindingInfo, vk::ShaderStageFlags)> = Vec::new();
    let mut push = (0u32, vk::ShaderStageFlags::empty());
    for s in stages {
        for b in s.bindings {
            match bindings.iter_mut().find(|(known, _)| known.binding == b.binding) {
                Some((known, flags)) if known.kind == b.kind && known.image_format == b.image_format => *flags |= s.stage,
                Some((known, _)) => {
                    return Err(Error::Internal(format!(
                        "{name}: binding {} is {:?} `{}` in one stage and {:?} `{}` in {}",
                        b.binding, known.kind, known.name, b.kind, b.name, s.name
                    )))
                }
                None => bindings.push((*b, s.stage)),
            }
        }
        if let Some(block) = s.push_constants {
            push = (push.0.max(block.bytes as u32), push.1 | s.stage);
        }
    }
    bindings.sort_by_key(|(b, _)| b.binding);
    Ok((bindings, push))
}

/// Checks that every specialisation value set is a constant the shaders declare.
fn check_spec(stages: &[&ShaderVariant], spec: &[(SpecId, u32)], name: &str) -> Result<()> {
    for (id, _) in spec {
        let declared = stages.iter().any(|s| {
            s.spec_constants.iter().any(|(i, _)| *i == id.0)
                || s.workgroup.iter().flatten().any(|d| matches!(d, WorkgroupDim::Spec { id: i, .. } if *i == id.0))
        });
        if !declared {
            return Err(Error::Internal(format!("{name}: specialisation constant {} is not declared by its shaders", id.0)));
        }
    }
    Ok(())
}

/// The pass a pipeline's name is for: its words before the variant's internals (`lighting` of
/// "lighting GBufferLayout { .. } BlinnPhong ..."), which a message shows instead of the whole key.
pub(crate) fn pass_name(name: &str) -> String {
    let words: Vec<&str> = name.split(' ').take_while(|w| !w.starts_with(|c: char| c.is_ascii_uppercase() || c == '{')).collect();
    if words.is_empty() {
        name.into()
    } else {
        words.join(" ")
    }
}

/// Checks a compute workgroup against maxComputeWorkGroupSize and maxComputeWorkGroupInvocations
/// (the spec guarantees only 128 invocations; illume's passes use up to 256).
fn check_workgroup(device: &Device, [x, y, z]: [u32; 3], name: &str) -> Result<()> {
    let caps = &device.capabilities;
    let (size, invocations) = (caps.limits.max_compute_work_group_size, caps.limits.max_compute_work_group_invocations);
    if x > size[0] || y > size[1] || z > size[2] || x as u64 * y as u64 * z as u64 > invocations as u64 {
        return Err(Error::Unsupported(format!(
            "{} needs a {x}×{y}×{z} workgroup; {} allows {}×{}×{} and {invocations} invocations \
             (maxComputeWorkGroupSize, maxComputeWorkGroupInvocations)",
            pass_name(name),
            caps.name,
            size[0],
            size[1],
            size[2]
        )));
    }
    Ok(())
}

/// Creates the descriptor-set layout and pipeline layout.
fn layouts(
    device: &Arc<Device>,
    bindings: &Bindings,
    push: PushRange,
    name: &str,
) -> Result<(vk::DescriptorSetLayout, vk::PipelineLayout)> {
    let set_bindings: Vec<vk::DescriptorSetLayoutBinding> = bindings
        .iter()
        .map(|(b, stages)| {
            vk::DescriptorSetLayoutBinding::default()
                .binding(b.binding)
                .descriptor_type(b.kind.vk())
                .descriptor_count(b.count)
                .stage_flags(*stages)
        })
        .collect();
    let set_info = vk::DescriptorSetLayoutCreateInfo::default().bindings(&set_bindings);
    let ranges = [vk::PushConstantRange { stage_flags: push.1, offset: 0, size: push.0 }];
    // SAFETY: a valid create-info; destroyed with the Pipeline, or below on failure.
    let set_layout =
        device.create("vkCreateDescriptorSetLayout", || unsafe { device.raw.create_descriptor_set_layout(&set_info, None) })?;
    device.name(set_layout, &format!("{name} set layout"));
    let set_layouts = [set_layout];
    let info = vk::PipelineLayoutCreateInfo::default().set_layouts(&set_layouts).push_constant_ranges(if push.0 > 0 {
        &ranges
    } else {
        &[]
    });
    // SAFETY: as above.
    match device.create("vkCreatePipelineLayout", || unsafe { device.raw.create_pipeline_layout(&info, None) }) {
        Ok(layout) => {
            device.name(layout, &format!("{name} layout"));
            Ok((set_layout, layout))
        }
        Err(e) => {
            // SAFETY: nothing uses the set layout yet.
            unsafe { device.raw.destroy_descriptor_set_layout(set_layout, None) };
            Err(e)
        }
    }
}

/// Specialisation constants as map entries and data.
fn specialization(values: &[(SpecId, u32)]) -> (Vec<vk::SpecializationMapEntry>, Vec<u8>) {
    let entries = values
        .iter()
        .enumerate()
        .map(|(i, &(id, _))| vk::SpecializationMapEntry { constant_id: id.0, offset: 4 * i as u32, size: 4 })
        .collect();
    let data = values.iter().flat_map(|&(_, v)| v.to_ne_bytes()).collect();
    (entries, data)
}

impl Pipeline {
    /// Layouts made first, pipeline second: on failure the layouts are destroyed with the half-made
    /// `Pipeline` (its `raw` still null, which vkDestroyPipeline accepts).
    fn with_layouts(
        device: &Arc<Device>,
        stages: &[&ShaderVariant],
        spec: &[(SpecId, u32)],
        name: &str,
        bind_point: vk::PipelineBindPoint,
        color_attachments: u32,
    ) -> Result<Self> {
        // The device must support what the modules declare (features, subgroup operations): a
        // module it cannot take is an error naming the shader, never a driver's undefined behaviour.
        for stage in stages {
            device.capabilities.require(stage.name, &stage.needs())?;
        }
        check_spec(stages, spec, name)?;
        let (bindings, push_constants) = interface(stages, name)?;
        let workgroup = match stages.first().and_then(|s| s.workgroup) {
            Some(dims) => dims.map(|d| match d {
                WorkgroupDim::Fixed(n) => n,
                WorkgroupDim::Spec { id, default } => spec.iter().find(|(i, _)| i.0 == id).map_or(default, |&(_, v)| v),
            }),
            None => [1, 1, 1],
        };
        check_workgroup(device, workgroup, name)?;
        let layout_bindings: Vec<LayoutBinding> =
            bindings.iter().map(|(b, stages)| LayoutBinding { ty: b.kind.vk(), count: b.count, stages: *stages }).collect();
        let used = stages.iter().fold(vk::ShaderStageFlags::empty(), |all, s| all | s.stage);
        valid_usage::pipeline_layout(&device.capabilities, name, &layout_bindings, push_constants.0, used, color_attachments)?;
        let (set_layout, layout) = layouts(device, &bindings, push_constants, name)?;
        Ok(Pipeline {
            device: device.clone(),
            raw: vk::Pipeline::null(),
            layout,
            set_layout,
            bind_point,
            name: name.to_string(),
            bindings,
            push_constants,
            workgroup,
        })
    }

    pub fn compute(
        device: &Arc<Device>,
        cache: vk::PipelineCache,
        shader: &ShaderVariant,
        spec: &[(SpecId, u32)],
        name: &str,
    ) -> Result<Self> {
        let mut pipeline = Pipeline::with_layouts(device, &[shader], spec, name, vk::PipelineBindPoint::COMPUTE, 0)?;
        let module = ShaderModule::new(device, shader.spirv, shader.name)?;
        let (entries, data) = specialization(spec);
        let spec_info = vk::SpecializationInfo::default().map_entries(&entries).data(&data);
        let stage = vk::PipelineShaderStageCreateInfo::default()
            .stage(vk::ShaderStageFlags::COMPUTE)
            .module(module.raw)
            .name(c"main")
            .specialization_info(&spec_info);
        let info = [vk::ComputePipelineCreateInfo::default().stage(stage).layout(pipeline.layout)];
        // SAFETY: module and layout are live; the create-info points at locals; the cache may be used
        // by several threads at once (it is internally synchronised).
        pipeline.raw = device.create("vkCreateComputePipelines", || {
            unsafe { device.raw.create_compute_pipelines(cache, &info, None) }.map(|p| p[0]).map_err(|(_, e)| e)
        })?;
        device.name(pipeline.raw, name);
        Ok(pipeline)
    }

    /// A graphics pipeline for dynamic rendering (no VkRenderPass): triangle lists, no culling in
    /// fixed function (the fragment shader culls single-sided back faces, per material), reversed-Z
    /// depth test GREATER with depth writes (or as `targets.blending` says), viewport and scissor
    /// dynamic. The vertex input is the vertex shader's declared inputs, looked up in `vertices` by
    /// name. What the device does not allow — attachments, formats, blending, vertex input,
    /// descriptors per stage past its limits — is an `Unsupported` error naming the limit or VUID.
    #[allow(clippy::too_many_arguments)]
    pub fn graphics(
        device: &Arc<Device>,
        cache: vk::PipelineCache,
        vertex: &ShaderVariant,
        fragment: &ShaderVariant,
        vertices: &VertexLayout,
        targets: &GraphicsTargets,
        spec: &[(SpecId, u32)],
        name: &str,
    ) -> Result<Self> {
        let mut attributes = Vec::new();
        let mut vertex_bindings: Vec<vk::VertexInputBindingDescription> = Vec::new();
        for &(location, input, format) in vertex.vertex_inputs {
            let attribute = input.strip_prefix("in_").and_then(|n| {
                vertices.buffers.iter().enumerate().find_map(|(binding, (stride, attributes))| {
                    attributes.iter().find(|(a, _, _)| *a == n).map(|a| (binding as u32, *stride, a))
                })
            });
            match attribute {
                Some((binding, stride, &(_, offset, f))) if f == format => {
                    attributes.push(vk::VertexInputAttributeDescription { location, binding, format, offset });
                    // Only the buffers the shader reads are bindings of the pipeline (and bound by the pass).
                    if !vertex_bindings.iter().any(|b| b.binding == binding) {
                        vertex_bindings.push(vk::VertexInputBindingDescription {
                            binding,
                            stride,
                            input_rate: vk::VertexInputRate::VERTEX,
                        });
                    }
                }
                Some((_, _, &(a, _, f))) => {
                    return Err(Error::Internal(format!(
                        "{name}: {} reads {input} as {format:?}, the vertex's {a} is {f:?}",
                        vertex.name
                    )))
                }
                None => {
                    return Err(Error::Internal(format!("{name}: {} reads {input}, which the vertex layout lacks", vertex.name)))
                }
            }
        }
        let vertex_input = vk::PipelineVertexInputStateCreateInfo::default()
            .vertex_binding_descriptions(&vertex_bindings)
            .vertex_attribute_descriptions(&attributes);
        // What the device must allow of this pipeline, checked here so that a pass asking for more
        // is an error naming the limit, never invalid usage that a lenient driver lets through (the
        // descriptors each stage reaches are checked with the layout, in with_layouts).
        let caps = &device.capabilities;
        let blends = matches!(targets.blending, Blending::Over | Blending::OverLayer);
        valid_usage::attachment_formats(caps, name, targets.color_formats, targets.depth_format, blends)?;
        valid_usage::vertex_input(caps, name, &attributes, &vertex_bindings)?;
        let attachments = targets.color_formats.len() as u32;
        valid_usage::color_attachments(caps, name, attachments)?;
        let mut pipeline =
            Pipeline::with_layouts(device, &[vertex, fragment], spec, name, vk::PipelineBindPoint::GRAPHICS, attachments)?;
        let vs = ShaderModule::new(device, vertex.spirv, vertex.name)?;
        let fs = ShaderModule::new(device, fragment.spirv, fragment.name)?;
        let (entries, data) = specialization(spec);
        let spec_info = vk::SpecializationInfo::default().map_entries(&entries).data(&data);
        let stages = [
            vk::PipelineShaderStageCreateInfo::default()
                .stage(vk::ShaderStageFlags::VERTEX)
                .module(vs.raw)
                .name(c"main")
                .specialization_info(&spec_info),
            vk::PipelineShaderStageCreateInfo::default()
                .stage(vk::ShaderStageFlags::FRAGMENT)
                .module(fs.raw)
                .name(c"main")
                .specialization_info(&spec_info),
        ];
        let assembly = vk::PipelineInputAssemblyStateCreateInfo::default().topology(vk::PrimitiveTopology::TRIANGLE_LIST);
        let viewport = vk::PipelineViewportStateCreateInfo::default().viewport_count(1).scissor_count(1);
        let raster = vk::PipelineRasterizationStateCreateInfo::default()
            .polygon_mode(vk::PolygonMode::FILL)
            .cull_mode(vk::CullModeFlags::NONE)
            .front_face(vk::FrontFace::COUNTER_CLOCKWISE)
            .line_width(1.0);
        let multisample = vk::PipelineMultisampleStateCreateInfo::default().rasterization_samples(vk::SampleCountFlags::TYPE_1);
        let depth = vk::PipelineDepthStencilStateCreateInfo::default()
            .depth_test_enable(true)
            .depth_write_enable(targets.blending == Blending::Opaque)
            .depth_compare_op(match targets.blending {
                Blending::OpaqueAtEqualDepth => vk::CompareOp::EQUAL,
                _ => vk::CompareOp::GREATER,
            });
        let attachment = vk::PipelineColorBlendAttachmentState::default().color_write_mask(vk::ColorComponentFlags::RGBA);
        let over = attachment
            .blend_enable(true)
            .src_color_blend_factor(vk::BlendFactor::SRC_ALPHA)
            .dst_color_blend_factor(vk::BlendFactor::ONE_MINUS_SRC_ALPHA)
            .color_blend_op(vk::BlendOp::ADD)
            .dst_alpha_blend_factor(vk::BlendFactor::ONE_MINUS_SRC_ALPHA)
            .alpha_blend_op(vk::BlendOp::ADD);
        let attachment = match targets.blending {
            Blending::Opaque | Blending::OpaqueAtEqualDepth => attachment,
            Blending::Over => over.src_alpha_blend_factor(vk::BlendFactor::ONE),
            Blending::OverLayer => over.src_alpha_blend_factor(vk::BlendFactor::ZERO),
        };
        let blend_attachments = vec![attachment; targets.color_formats.len()];
        let blend = vk::PipelineColorBlendStateCreateInfo::default().attachments(&blend_attachments);
        let dynamic_states = [vk::DynamicState::VIEWPORT, vk::DynamicState::SCISSOR];
        let dynamic = vk::PipelineDynamicStateCreateInfo::default().dynamic_states(&dynamic_states);
        // Dynamic rendering: the attachment formats are declared here instead of in a VkRenderPass.
        let mut rendering = vk::PipelineRenderingCreateInfo::default()
            .color_attachment_formats(targets.color_formats)
            .depth_attachment_format(targets.depth_format);
        let info = [vk::GraphicsPipelineCreateInfo::default()
            .stages(&stages)
            .vertex_input_state(&vertex_input)
            .input_assembly_state(&assembly)
            .viewport_state(&viewport)
            .rasterization_state(&raster)
            .multisample_state(&multisample)
            .depth_stencil_state(&depth)
            .color_blend_state(&blend)
            .dynamic_state(&dynamic)
            .layout(pipeline.layout)
            .push_next(&mut rendering)];
        // SAFETY: all referenced objects are live and the create-info points at locals.
        pipeline.raw = device.create("vkCreateGraphicsPipelines", || {
            unsafe { device.raw.create_graphics_pipelines(cache, &info, None) }.map(|p| p[0]).map_err(|(_, e)| e)
        })?;
        device.name(pipeline.raw, name);
        Ok(pipeline)
    }

    /// Binds the pipeline and its descriptor set.
    pub fn bind(&self, cmd: vk::CommandBuffer, set: vk::DescriptorSet) {
        // SAFETY: `cmd` is recording; the pipeline and the set (allocated for its layout) live until
        // the frame's fence signals.
        unsafe {
            self.device.raw.cmd_bind_pipeline(cmd, self.bind_point, self.raw);
            self.device.raw.cmd_bind_descriptor_sets(cmd, self.bind_point, self.layout, 0, &[set], &[]);
        }
    }

    /// Pushes `value` as the push-constant block. A block of another size than the shaders declare is
    /// a bug: the layout tests (tests/shader_interface.rs) compare every push struct with its block.
    pub fn push<T: bytemuck::Pod>(&self, cmd: vk::CommandBuffer, value: &T) {
        assert_eq!(std::mem::size_of::<T>() as u32, self.push_constants.0, "{}: push-constant size", self.name);
        // SAFETY: `cmd` is recording with this pipeline bound; the range is the layout's.
        unsafe { self.device.raw.cmd_push_constants(cmd, self.layout, self.push_constants.1, 0, bytemuck::bytes_of(value)) };
    }

    /// The workgroups of this compute pipeline that cover `invocations` (x, y).
    pub fn groups(&self, invocations: [u32; 2]) -> [u32; 2] {
        [invocations[0].div_ceil(self.workgroup[0]), invocations[1].div_ceil(self.workgroup[1])]
    }

    /// The dispatches that cover `invocations` (x, y): the grid of [`Pipeline::groups`] in pieces
    /// within the device's maxComputeWorkGroupCount, one vkCmdDispatch each. The shader adds its
    /// piece's `first` (a push constant) to gl_WorkGroupID.
    pub fn pieces(&self, invocations: [u32; 2]) -> Vec<DispatchPiece> {
        let [max_x, max_y, _] = self.device.capabilities.limits.max_compute_work_group_count;
        dispatch_pieces(self.groups(invocations), [max_x, max_y])
    }

    /// Records vkCmdDispatch of `groups` (x, y) workgroups of this compute pipeline. A grid past the
    /// device's maxComputeWorkGroupCount is refused, nothing recorded: a caller with a larger grid
    /// dispatches it in [`Pipeline::pieces`].
    pub fn dispatch(&self, cmd: vk::CommandBuffer, groups: [u32; 2]) -> Result<()> {
        let max = self.device.capabilities.limits.max_compute_work_group_count;
        if groups[0] > max[0] || groups[1] > max[1] {
            return Err(Error::Internal(format!(
                "{}: a dispatch of {}×{}×1 workgroups passes the device's maxComputeWorkGroupCount {}×{}×{} \
                 (VUID-vkCmdDispatch-groupCountX-00386, -groupCountY-00387)",
                self.name, groups[0], groups[1], max[0], max[1], max[2]
            )));
        }
        // SAFETY: `cmd` is recording outside a rendering instance with this compute pipeline bound;
        // the counts are within the device's limits (checked above).
        unsafe { self.device.raw.cmd_dispatch(cmd, groups[0], groups[1], 1) };
        Ok(())
    }
}

/// A part of a compute grid that one vkCmdDispatch covers: its first workgroup in the whole grid and
/// its workgroup counts (x, y).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct DispatchPiece {
    pub first: [u32; 2],
    pub groups: [u32; 2],
}

/// The grid of `groups` (x, y) in pieces of at most `max` workgroups each way, row by row, together
/// covering it once. Each piece is a dispatch of its own with its offset pushed: a dispatch's counts
/// must be within maxComputeWorkGroupCount (VUID-vkCmdDispatch-groupCountX-00386), and
/// vkCmdDispatchBase's base offset does not lift that (VUID-vkCmdDispatchBase-groupCountX-00424:
/// base + count within it too). An empty grid has no pieces.
pub fn dispatch_pieces(groups: [u32; 2], max: [u32; 2]) -> Vec<DispatchPiece> {
    let split = |total: u32, max: u32| {
        let max = max.max(1);
        (0..total.div_ceil(max)).map(move |i| (i * max, max.min(total - i * max)))
    };
    split(groups[1], max[1])
        .flat_map(|(y, ny)| split(groups[0], max[0]).map(move |(x, nx)| DispatchPiece { first: [x, y], groups: [nx, ny] }))
        .collect()
}

impl Drop for Pipeline {
    fn drop(&mut self) {
        if self.device.hung() {
            return;
        }
        // SAFETY: no command buffer using the pipeline is pending (every submit waits on its fence);
        // a null pipeline (creation failed after the layouts) is ignored by vkDestroyPipeline.
        unsafe {
            self.device.raw.destroy_pipeline(self.raw, None);
            self.device.raw.destroy_pipeline_layout(self.layout, None);
            self.device.raw.destroy_descriptor_set_layout(self.set_layout, None);
        }
    }
}

/// Every pipeline made so far, by name, and the VkPipelineCache they are made through. A pipeline's
/// name says everything it was made from (shader variant, specialisation values, workgroup), so the
/// name is the key: one string, also what the validation layer and RenderDoc show.
pub struct Pipelines {
    // Field order is drop order: the pipelines go before the cache (which saves itself on drop).
    map: Mutex<HashMap<String, Arc<Pipeline>>>,
    pub cache: PipelineCache,
}

impl Pipelines {
    pub fn new(cache: PipelineCache) -> Self {
        Pipelines { map: Mutex::new(HashMap::new()), cache }
    }

    /// The pipeline named `name`, made by `create` (given the VkPipelineCache) on first use.
    pub fn get(&self, name: String, create: impl FnOnce(vk::PipelineCache, &str) -> Result<Pipeline>) -> Result<Arc<Pipeline>> {
        let mut map = self.map.lock().unwrap_or_else(|e| e.into_inner());
        if let Some(p) = map.get(&name) {
            return Ok(p.clone());
        }
        let pipeline = Arc::new(create(self.cache.raw, &name)?);
        map.insert(name, pipeline.clone());
        Ok(pipeline)
    }

    /// How many pipelines have been made.
    pub fn len(&self) -> usize {
        self.map.lock().unwrap_or_else(|e| e.into_inner()).len()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

#[cfg(test)]
mod tests {
    use super::pass_name;

    #[test]
    fn a_pipeline_is_named_by_its_pass_in_messages() {
        let key = "lighting GBufferLayout { position: Depth, normal: F16 } BlinnPhong SceneFeatures { spot: true } Tiled 16x16";
        assert_eq!(pass_name(key), "lighting");
        assert_eq!(pass_name("tile culling GBufferLayout { position: F32 } None"), "tile culling");
        assert_eq!(pass_name("blend composite"), "blend composite");
        assert_eq!(pass_name("Odd"), "Odd");
    }
}
