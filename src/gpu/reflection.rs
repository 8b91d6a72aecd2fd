//! What each compiled shader declares, as build.rs reflected it from the SPIR-V: its descriptor
//! bindings, push-constant block, specialisation constants, vertex inputs, workgroup size and the
//! layouts of the structs the host writes.
//!
//! The GLSL is the one place these are written down. Rust reads them from here:
//! - typed binding constants per shader file (`lighting_comp::G_POSITION: StorageImage`), so a
//!   descriptor is bound by its GLSL name and a renamed or retyped binding fails to compile;
//! - [`spec`]: specialisation ids by name;
//! - [`ShaderVariant`]: the data pipeline creation builds set layouts, push ranges and vertex input
//!   from, and checks every descriptor write and specialisation value against;
//! - tests/shader_interface.rs compares the Rust mirrors of push-constant blocks and buffer structs
//!   with [`ShaderVariant::structs`] member by member.

use crate::vulkan::capabilities::{Feature, Need};
use ash::vk;

/// One compiled variant of one GLSL file (e.g. `lighting.comp.p2n2`).
#[derive(Debug)]
pub struct ShaderVariant {
    pub name: &'static str,
    pub stage: vk::ShaderStageFlags,
    pub spirv: &'static [u8],
    /// The SPIR-V capabilities its module declares (what a device must support to take it).
    pub capabilities: &'static [SpirvCapability],
    /// Whether its workgroup size is set by OpExecutionModeId (LocalSizeId: needs maintenance4).
    pub local_size_id: bool,
    pub bindings: &'static [BindingInfo],
    pub push_constants: Option<BlockInfo>,
    /// (constant_id, name)
    pub spec_constants: &'static [(u32, &'static str)],
    /// (location, name, format) of a vertex shader's inputs.
    pub vertex_inputs: &'static [(u32, &'static str, vk::Format)],
    pub workgroup: Option<[WorkgroupDim; 3]>,
    /// Every named struct in its blocks: push constants, buffer blocks, their element structs.
    pub structs: &'static [BlockInfo],
}

/// A SPIR-V capability an embedded module declares (build.rs maps every one it meets).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SpirvCapability {
    Matrix,
    Shader,
    ImageQuery,
    /// gl_PrimitiveID in a fragment shader: the geometryShader feature.
    Geometry,
    /// Storage images of formats outside the basic set (RG16_SNORM): shaderStorageImageExtendedFormats.
    StorageImageExtendedFormats,
    /// Subgroup operations: the device's supported subgroup operations in the shader's stage.
    GroupNonUniform,
    GroupNonUniformArithmetic,
    GroupNonUniformBallot,
}

impl ShaderVariant {
    /// What a device needs to run the module: its capabilities' features and subgroup operations,
    /// and maintenance4 for LocalSizeId. Checked before a pipeline is made of it.
    pub fn needs(&self) -> Vec<Need> {
        let subgroup = |ops| Some(Need::Subgroup(self.stage, ops));
        let mut needs: Vec<Need> = self
            .capabilities
            .iter()
            .filter_map(|c| match c {
                SpirvCapability::Matrix | SpirvCapability::Shader | SpirvCapability::ImageQuery => None,
                SpirvCapability::Geometry => Some(Need::Feature(Feature::GeometryShader)),
                SpirvCapability::StorageImageExtendedFormats => Some(Need::Feature(Feature::ShaderStorageImageExtendedFormats)),
                SpirvCapability::GroupNonUniform => subgroup(vk::SubgroupFeatureFlags::BASIC),
                SpirvCapability::GroupNonUniformArithmetic => subgroup(vk::SubgroupFeatureFlags::ARITHMETIC),
                SpirvCapability::GroupNonUniformBallot => subgroup(vk::SubgroupFeatureFlags::BALLOT),
            })
            .collect();
        if self.local_size_id {
            needs.push(Need::Feature(Feature::Maintenance4));
        }
        needs
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DescriptorKind {
    StorageImage,
    StorageBuffer,
    UniformBuffer,
    /// An array of combined image samplers (`uniform sampler2D textures[N]`).
    SampledImages,
    /// A sampled image without a sampler (`uniform texture2D`), read with texelFetch.
    SampledImage,
}

impl DescriptorKind {
    pub fn vk(self) -> vk::DescriptorType {
        match self {
            DescriptorKind::StorageImage => vk::DescriptorType::STORAGE_IMAGE,
            DescriptorKind::StorageBuffer => vk::DescriptorType::STORAGE_BUFFER,
            DescriptorKind::UniformBuffer => vk::DescriptorType::UNIFORM_BUFFER,
            DescriptorKind::SampledImages => vk::DescriptorType::COMBINED_IMAGE_SAMPLER,
            DescriptorKind::SampledImage => vk::DescriptorType::SAMPLED_IMAGE,
        }
    }
}

#[derive(Clone, Copy, Debug)]
pub struct BindingInfo {
    pub binding: u32,
    pub kind: DescriptorKind,
    /// The variable's name, or the block's for an unnamed block (`Lights`).
    pub name: &'static str,
    /// The format a storage image is declared with.
    pub image_format: Option<vk::Format>,
    /// A uniform block's size in bytes.
    pub uniform_bytes: Option<usize>,
    /// Descriptors in the binding: 1, or a texture array's length.
    pub count: u32,
}

/// A struct or block: its size and members as (name, offset, bytes); a runtime array has 0 bytes.
#[derive(Clone, Copy, Debug)]
pub struct BlockInfo {
    pub name: &'static str,
    pub bytes: usize,
    pub members: &'static [(&'static str, usize, usize)],
}

/// One dimension of a compute shader's workgroup size.
#[derive(Clone, Copy, Debug)]
pub enum WorkgroupDim {
    Fixed(u32),
    /// `local_size_x_id = id`: set by the specialisation constant `id`, else `default`.
    Spec {
        id: u32,
        default: u32,
    },
}

/// A specialisation constant's id.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct SpecId(pub u32);

/// A storage image binding of some shader.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct StorageImage {
    pub binding: u32,
}

/// A storage buffer binding of some shader.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct StorageBuffer {
    pub binding: u32,
}

/// A uniform buffer binding of some shader, with its block's size (the range to bind).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct UniformBuffer {
    pub binding: u32,
    pub bytes: usize,
}

/// A sampled image (without sampler) binding of some shader.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SampledImage {
    pub binding: u32,
}

/// An array of combined image samplers of some shader, with its length.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SampledImages {
    pub binding: u32,
    pub count: u32,
}

include!(concat!(env!("OUT_DIR"), "/shader_interface.rs"));

/// The variant named `name` (e.g. `lighting.comp.p2n2`).
pub fn variant(name: &str) -> crate::error::Result<&'static ShaderVariant> {
    VARIANTS
        .iter()
        .find(|v| v.name == name)
        .ok_or_else(|| crate::error::Error::Internal(format!("no embedded shader named {name}")))
}
