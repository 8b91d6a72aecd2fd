//! Compiles every GLSL shader under glsl/ to SPIR-V with shaderc (glslang) at build time, embeds it,
//! and reflects each shader's interface for the Rust side.
//!
//! - `#include` paths are relative to glsl/ whatever folder the including shader is in, so the
//!   examples' shaders (glsl/examples/) include the engine's `lighting.glsl` as every shader does.
//! - `interface.glsl`, which the shaders include, is written from src/gpu/interface.rs (the numbers
//!   both sides share, defined once there).
//! - Shaders with variants (G-buffer layout, shading method) are compiled once per combination of
//!   macro values; `gpu::reflection::variant` finds the SPIR-V by name.
//! - Each variant is compiled a second time without optimisation, which keeps every declaration and
//!   its name, and reflected with spirq: descriptor bindings, push-constant block, specialisation
//!   constants, vertex inputs, workgroup size and the layouts of the structs the host writes. The
//!   result is generated Rust (`shader_interface.rs`, included by src/gpu/reflection.rs): named,
//!   typed binding constants per shader file, specialisation ids by name, and the reflection data
//!   that pipeline creation and the layout tests check the Rust side against.
//!
//! A shader error fails the build with glslang's message (file and line); so does an interface that
//! contradicts itself (one binding name with two numbers, one specialisation constant with two ids).

// The crate uses more of this file than the build script does.
#[allow(dead_code)]
#[path = "src/gpu/interface.rs"]
mod interface;

use interface::{
    gbuffer_outputs, material_inputs, mesh_ids, method, normal_encoding, position_encoding, subgroups, surface_fetch,
};
use spirq::prelude::*;
use spirq::ty::{DescriptorType, ScalarType, Type};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// (macro, letter in the variant name, values).
type Axis = (&'static str, char, &'static [u32]);
const GBUFFER_VERTEX: &[Axis] = &[("MESH_IDS", 'i', mesh_ids::ALL), ("MATERIAL_INPUTS", 't', material_inputs::ALL)];
const GBUFFER_FRAGMENT: &[Axis] = &[
    ("POSITION_ENCODING", 'p', position_encoding::ALL),
    ("NORMAL_ENCODING", 'n', normal_encoding::ALL),
    ("MESH_IDS", 'i', mesh_ids::ALL),
    ("MATERIAL_INPUTS", 't', material_inputs::ALL),
    ("GBUFFER_OUTPUTS", 'o', &[gbuffer_outputs::ALL]),
];
// The G-buffer in two draws (too few colour attachments for one): the first (position, normal,
// material word) per layout, the second (tint and glow, mesh ids) for every layout alike.
const GBUFFER_GEOMETRY: &[Axis] = &[
    ("POSITION_ENCODING", 'p', position_encoding::ALL),
    ("NORMAL_ENCODING", 'n', normal_encoding::ALL),
    ("MESH_IDS", 'i', &[mesh_ids::OFF]),
    ("MATERIAL_INPUTS", 't', material_inputs::ALL),
    ("GBUFFER_OUTPUTS", 'o', &[gbuffer_outputs::GEOMETRY]),
];
const GBUFFER_SURFACE: &[Axis] = &[
    ("MESH_IDS", 'i', mesh_ids::ALL),
    ("MATERIAL_INPUTS", 't', material_inputs::ALL),
    ("GBUFFER_OUTPUTS", 'o', &[gbuffer_outputs::SURFACE]),
];
// The compute passes that may use subgroup operations also come without them (src/passes/needs.rs).
const LAYOUT_SUBGROUPS: &[Axis] = &[
    ("POSITION_ENCODING", 'p', position_encoding::ALL),
    ("NORMAL_ENCODING", 'n', normal_encoding::ALL),
    ("SUBGROUPS", 'g', subgroups::ALL),
];
// The lighting pass also reads the G-buffer's material inputs, or not.
const LIGHTING: &[Axis] = &[
    ("POSITION_ENCODING", 'p', position_encoding::ALL),
    ("NORMAL_ENCODING", 'n', normal_encoding::ALL),
    ("SUBGROUPS", 'g', subgroups::ALL),
    ("MATERIAL_INPUTS", 't', material_inputs::ALL),
];
// With material inputs, the per-vertex and per-triangle lighting multiply kd by COLOR_0.
// And they read materials and lights from storage buffers or, on devices of few, uniform blocks.
const SURFACE_METHOD: &[Axis] = &[
    ("METHOD", 'm', method::SURFACE),
    ("MATERIAL_INPUTS", 't', material_inputs::ALL),
    ("SURFACE_FETCH", 'f', surface_fetch::ALL),
];
const RASTER_METHOD: &[Axis] = &[("METHOD", 'm', method::RASTER), ("MATERIAL_INPUTS", 't', material_inputs::ALL)];
const SHADERS: &[(&str, shaderc::ShaderKind, &[Axis])] = &[
    ("gbuffer.vert", shaderc::ShaderKind::Vertex, GBUFFER_VERTEX),
    ("gbuffer.frag", shaderc::ShaderKind::Fragment, GBUFFER_FRAGMENT),
    ("gbuffer.frag", shaderc::ShaderKind::Fragment, GBUFFER_GEOMETRY),
    ("gbuffer.frag", shaderc::ShaderKind::Fragment, GBUFFER_SURFACE),
    ("lighting.comp", shaderc::ShaderKind::Compute, LIGHTING),
    ("tile_culling.comp", shaderc::ShaderKind::Compute, LAYOUT_SUBGROUPS),
    ("surface_lighting.comp", shaderc::ShaderKind::Compute, SURFACE_METHOD),
    ("raster_color.vert", shaderc::ShaderKind::Vertex, RASTER_METHOD),
    ("raster_color.frag", shaderc::ShaderKind::Fragment, RASTER_METHOD),
    ("blend_composite.comp", shaderc::ShaderKind::Compute, &[]),
    // examples/minimal_deferred.rs
    ("examples/minimal.vert", shaderc::ShaderKind::Vertex, &[]),
    ("examples/minimal.frag", shaderc::ShaderKind::Fragment, &[]),
    ("examples/minimal.comp", shaderc::ShaderKind::Compute, &[]),
];

/// One combination of the axes' values.
#[derive(Clone, Default)]
struct Combination {
    /// Each axis's letter and value (the variant's name).
    letters: Vec<(char, u32)>,
    /// The macro definitions it is compiled with.
    defines: Vec<(&'static str, String)>,
}

/// Every combination of the axes' values.
fn variants(axes: &[Axis]) -> Vec<Combination> {
    let mut out = vec![Combination::default()];
    for &(name, letter, values) in axes {
        out = out
            .into_iter()
            .flat_map(|c| {
                values.iter().map(move |&v| {
                    let mut c = c.clone();
                    c.letters.push((letter, v));
                    c.defines.push((name, v.to_string()));
                    c
                })
            })
            .collect();
    }
    out
}

fn main() {
    let glsl = Path::new(env!("CARGO_MANIFEST_DIR")).join("glsl");
    let out = PathBuf::from(std::env::var("OUT_DIR").expect("cargo sets OUT_DIR"));
    println!("cargo:rerun-if-changed=glsl");
    println!("cargo:rerun-if-changed=src/gpu/interface.rs");
    let header = interface::glsl_header();

    let compiler = shaderc::Compiler::new().expect("shaderc compiler");
    let mut reflected = Vec::new();
    let mut failed = false;
    for &(file, kind, axes) in SHADERS {
        let source = std::fs::read_to_string(glsl.join(file)).unwrap_or_else(|e| fail(file, &e.to_string()));
        for Combination { letters, defines } in variants(axes) {
            let name = interface::variant_name(file, &letters);
            let compiled = compile(&compiler, &glsl, &header, file, &source, kind, &defines, true)
                .and_then(|optimised| Ok((optimised, compile(&compiler, &glsl, &header, file, &source, kind, &defines, false)?)));
            let reflected_variant = compiled.and_then(|(optimised, declared)| {
                let (capabilities, local_size_id) = declared_capabilities(&optimised)?;
                Ok((optimised, reflect(&name, &declared)?, capabilities, local_size_id))
            });
            match reflected_variant {
                Ok((words, reflection, capabilities, local_size_id)) => {
                    let spv = out.join(format!("{}.spv", name.replace('/', "_")));
                    std::fs::write(&spv, words).expect("write SPIR-V to OUT_DIR");
                    reflected.push(Variant { file, name, kind, spv, reflection, capabilities, local_size_id });
                }
                Err(message) => {
                    eprintln!("error: shader {name}: {message}");
                    println!("cargo:warning=shader {name} failed (see stderr)");
                    failed = true;
                }
            }
        }
    }
    if failed {
        std::process::exit(1);
    }
    match generate(&reflected) {
        Ok(code) => std::fs::write(out.join("shader_interface.rs"), code).expect("write shader_interface.rs"),
        Err(message) => fail("interface", &message),
    }
}

#[allow(clippy::too_many_arguments)]
fn compile(
    compiler: &shaderc::Compiler,
    dir: &Path,
    header: &str,
    file: &str,
    source: &str,
    kind: shaderc::ShaderKind,
    defines: &[(&str, String)],
    optimise: bool,
) -> Result<Vec<u8>, String> {
    let mut options = shaderc::CompileOptions::new().ok_or("shaderc options")?;
    options.set_target_env(shaderc::TargetEnv::Vulkan, shaderc::EnvVersion::Vulkan1_3 as u32);
    options.set_optimization_level(if optimise {
        shaderc::OptimizationLevel::Performance
    } else {
        shaderc::OptimizationLevel::Zero
    });
    options.set_warnings_as_errors();
    for (k, v) in defines {
        options.add_macro_definition(k, Some(v));
    }
    let dir = dir.to_path_buf();
    let header = header.to_string();
    options.set_include_callback(move |requested, _type, _from, _depth| {
        if requested == "interface.glsl" {
            return Ok(shaderc::ResolvedInclude { resolved_name: "interface.glsl (generated)".into(), content: header.clone() });
        }
        let path = dir.join(requested);
        println!("cargo:rerun-if-changed={}", path.display());
        std::fs::read_to_string(&path)
            .map(|content| shaderc::ResolvedInclude { resolved_name: path.display().to_string(), content })
            .map_err(|e| format!("cannot include {requested}: {e}"))
    });
    let artifact =
        compiler.compile_into_spirv(source, kind, &format!("glsl/{file}"), "main", Some(&options)).map_err(|e| e.to_string())?;
    Ok(artifact.as_binary_u8().to_vec())
}

fn fail(what: &str, message: &str) -> ! {
    eprintln!("error: shader {what}: {message}");
    std::process::exit(1);
}

struct Variant {
    file: &'static str,
    name: String,
    kind: shaderc::ShaderKind,
    spv: PathBuf,
    reflection: Reflection,
    /// The SPIR-V capabilities the embedded (optimised) module declares, as `SpirvCapability` names.
    capabilities: Vec<&'static str>,
    /// Whether it sets its workgroup size with OpExecutionModeId (LocalSizeId).
    local_size_id: bool,
}

#[derive(Clone)]
struct Binding {
    binding: u32,
    /// The `DescriptorKind` variant.
    kind: &'static str,
    name: String,
    /// A storage image's format (a vk::Format name).
    format: Option<String>,
    uniform_bytes: Option<usize>,
    /// Descriptors in the binding (1, or a texture array's length).
    count: u32,
}

#[derive(Default)]
struct Reflection {
    bindings: Vec<Binding>,
    push: Option<Block>,
    spec: Vec<(u32, String)>,
    /// (location, name, vk format)
    inputs: Vec<(u32, String, &'static str)>,
    /// Each of x, y, z: a literal size or a specialisation id.
    workgroup: Option<[(u32, Option<u32>); 3]>,
    structs: Vec<Block>,
}

#[derive(Clone, PartialEq)]
struct Block {
    name: String,
    bytes: usize,
    /// (name, offset, bytes)
    members: Vec<(String, usize, usize)>,
}

/// spirq evaluates every OpSpecConstantOp and cannot evaluate some (LogicalNot of a bool, as in
/// `!SCENE_HAS_KHR`); reflection needs none of their values, so each becomes an OpUndef of its type.
fn without_spec_constant_ops(spirv: &[u8]) -> Vec<u32> {
    const OP_UNDEF: u32 = 1;
    const OP_SPEC_CONSTANT_OP: u32 = 52;
    let words: Vec<u32> = spirv.chunks_exact(4).map(|w| u32::from_le_bytes([w[0], w[1], w[2], w[3]])).collect();
    let mut out = words[..5.min(words.len())].to_vec(); // the header
    let mut i = 5;
    while i < words.len() {
        let (count, opcode) = ((words[i] >> 16) as usize, words[i] & 0xFFFF);
        if count == 0 || i + count > words.len() {
            break;
        }
        if opcode == OP_SPEC_CONSTANT_OP && count >= 4 {
            // Result type and result id, as an OpUndef.
            out.extend([(3 << 16) | OP_UNDEF, words[i + 1], words[i + 2]]);
        } else {
            out.extend_from_slice(&words[i..i + count]);
        }
        i += count;
    }
    out
}

/// The OpCapability declarations of a module, as `SpirvCapability` variant names (the device
/// features they need are checked before a pipeline is made: src/gpu/reflection.rs), and whether it
/// uses OpExecutionModeId (LocalSizeId needs maintenance4). A capability illume has no mapping for
/// fails the build, so that a new one is mapped before any device meets it.
fn declared_capabilities(spirv: &[u8]) -> Result<(Vec<&'static str>, bool), String> {
    const OP_CAPABILITY: u32 = 17;
    const OP_EXECUTION_MODE_ID: u32 = 331;
    let words: Vec<u32> = spirv.chunks_exact(4).map(|w| u32::from_le_bytes([w[0], w[1], w[2], w[3]])).collect();
    let (mut capabilities, mut local_size_id) = (Vec::new(), false);
    let mut i = 5;
    while i < words.len() {
        let (count, opcode) = ((words[i] >> 16) as usize, words[i] & 0xFFFF);
        if count == 0 || i + count > words.len() {
            break;
        }
        if opcode == OP_CAPABILITY && count == 2 {
            // Numbers from the SPIR-V specification's Capability table.
            capabilities.push(match words[i + 1] {
                0 => "Matrix",
                1 => "Shader",
                2 => "Geometry",
                49 => "StorageImageExtendedFormats",
                50 => "ImageQuery",
                61 => "GroupNonUniform",
                63 => "GroupNonUniformArithmetic",
                64 => "GroupNonUniformBallot",
                other => return Err(format!("SPIR-V capability {other} has no mapping in build.rs")),
            });
        }
        local_size_id |= opcode == OP_EXECUTION_MODE_ID;
        i += count;
    }
    Ok((capabilities, local_size_id))
}

fn reflect(variant: &str, spirv: &[u8]) -> Result<Reflection, String> {
    let words = without_spec_constant_ops(spirv);
    let entries =
        ReflectConfig::new().spv(words.as_slice()).ref_all_rscs(true).reflect().map_err(|e| format!("reflection failed: {e}"))?;
    let [entry] = entries.as_slice() else { return Err(format!("{} entry points, expected one", entries.len())) };
    let mut r = Reflection::default();
    for var in &entry.vars {
        match var {
            Variable::Descriptor { name, desc_bind, desc_ty, ty, nbind } => {
                // Arrays only of textures (a material's texture index picks one).
                let arrays = matches!(desc_ty, DescriptorType::CombinedImageSampler());
                if desc_bind.set() != 0 || (*nbind != 1 && !arrays) || *nbind == 0 {
                    return Err(format!(
                        "descriptor {name:?}: illume's pipelines have one set (0) of single descriptors and sized texture arrays"
                    ));
                }
                let name = block_name(name.as_deref(), ty).ok_or_else(|| format!("binding {} has no name", desc_bind.bind()))?;
                let (kind, format, bytes) = match desc_ty {
                    DescriptorType::StorageBuffer(_) => ("StorageBuffer", None, None),
                    DescriptorType::UniformBuffer() => ("UniformBuffer", None, ty.nbyte()),
                    DescriptorType::StorageImage(_) => {
                        let Type::StorageImage(image) = ty else {
                            return Err(format!("{name}: a storage image without image type"));
                        };
                        (
                            "StorageImage",
                            Some(image_format(&format!("{:?}", image.fmt)).map_err(|e| format!("{name}: {e}"))?.to_string()),
                            None,
                        )
                    }
                    DescriptorType::CombinedImageSampler() => ("SampledImages", None, None),
                    DescriptorType::SampledImage() => ("SampledImage", None, None),
                    other => return Err(format!("{name}: descriptor type {other:?} is not used by illume")),
                };
                r.bindings.push(Binding { binding: desc_bind.bind(), kind, name, format, uniform_bytes: bytes, count: *nbind });
                collect_structs(ty, &mut r.structs);
            }
            Variable::PushConstant { ty, .. } => {
                let Type::Struct(s) = ty else { return Err("push constants that are not a block".into()) };
                r.push = Some(block(s)?);
                collect_structs(ty, &mut r.structs);
            }
            // Unnamed: a workgroup size (`local_size_x_id`), named from the execution mode below.
            Variable::SpecConstant { name: Some(name), spec_id, .. } => r.spec.push((*spec_id, name.clone())),
            Variable::Input { name, location, ty } if entry.exec_model == spirq::spirv::ExecutionModel::Vertex => {
                let name = name.clone().ok_or_else(|| format!("vertex input {} has no name", location.loc()))?;
                r.inputs.push((location.loc(), name, vertex_format(ty).ok_or_else(|| format!("vertex input type {ty:?}"))?));
            }
            _ => {}
        }
    }
    for mode in &entry.exec_modes {
        use spirq::spirv::ExecutionMode as M;
        if matches!(mode.exec_mode, M::LocalSize | M::LocalSizeId) {
            let dims: Vec<(u32, Option<u32>)> = mode
                .operands
                .iter()
                .map(|c| match c.value {
                    spirq::constant::ConstantValue::U32(x) => Ok((x, c.spec_id)),
                    spirq::constant::ConstantValue::S32(x) => Ok((x as u32, c.spec_id)),
                    ref other => Err(format!("workgroup size {other:?}")),
                })
                .collect::<Result<_, _>>()?;
            r.workgroup = Some(dims.try_into().map_err(|_| "a workgroup size without three dimensions".to_string())?);
        }
    }
    r.bindings.sort_by_key(|b| b.binding);
    r.spec.sort();
    r.inputs.sort();
    let _ = variant;
    Ok(r)
}

/// A descriptor's name: the variable's (`g_position`), else its block's (`Lights` for
/// `buffer Lights { Light lights[]; };`).
fn block_name(var: Option<&str>, ty: &Type) -> Option<String> {
    match (var.filter(|n| !n.is_empty()), ty) {
        (Some(n), _) => Some(n.to_string()),
        (None, Type::Struct(s)) => s.name.clone(),
        _ => None,
    }
}

fn block(s: &spirq::ty::StructType) -> Result<Block, String> {
    let name = s.name.clone().unwrap_or_default();
    let members = s
        .members
        .iter()
        .map(|m| {
            let n = m.name.clone().ok_or_else(|| format!("{name}: a member without a name"))?;
            let offset = m.offset.ok_or_else(|| format!("{name}.{n}: no offset"))?;
            // A runtime array has no size of its own: 0.
            Ok((n, offset, m.ty.nbyte().unwrap_or(0)))
        })
        .collect::<Result<Vec<_>, String>>()?;
    let bytes = members.last().map_or(0, |(_, o, b)| o + b);
    Ok(Block { name, bytes, members })
}

/// The named structs inside a block, element types of arrays included (`Light` in `Lights`).
fn collect_structs(ty: &Type, out: &mut Vec<Block>) {
    match ty {
        Type::Struct(s) => {
            if let Ok(b) = block(s) {
                if !b.name.is_empty() && !out.contains(&b) {
                    out.push(b);
                }
            }
            for m in &s.members {
                collect_structs(&m.ty, out);
            }
        }
        Type::Array(a) => collect_structs(&a.element_ty, out),
        _ => {}
    }
}

fn image_format(spirv: &str) -> Result<&'static str, String> {
    Ok(match spirv {
        "Rgba32f" => "R32G32B32A32_SFLOAT",
        "Rgba16f" => "R16G16B16A16_SFLOAT",
        "R32f" => "R32_SFLOAT",
        "Rg16Snorm" => "R16G16_SNORM",
        "R32ui" => "R32_UINT",
        other => return Err(format!("storage image format {other} has no mapping in build.rs")),
    })
}

fn vertex_format(ty: &Type) -> Option<&'static str> {
    match ty {
        Type::Scalar(ScalarType::Integer { bits: 32, is_signed: false }) => Some("R32_UINT"),
        Type::Scalar(ScalarType::Float { bits: 32 }) => Some("R32_SFLOAT"),
        Type::Vector(v) if v.scalar_ty == (ScalarType::Float { bits: 32 }) => {
            [None, None, Some("R32G32_SFLOAT"), Some("R32G32B32_SFLOAT"), Some("R32G32B32A32_SFLOAT")]
                .get(v.nscalar as usize)
                .copied()
                .flatten()
        }
        _ => None,
    }
}

/// `g_position` → `G_POSITION`, `FewLights` → `FEW_LIGHTS`.
fn constant_name(name: &str) -> String {
    let mut out = String::new();
    let mut previous_lower = false;
    for c in name.chars() {
        if c.is_ascii_uppercase() && previous_lower {
            out.push('_');
        }
        previous_lower = c.is_ascii_lowercase() || c.is_ascii_digit();
        out.push(c.to_ascii_uppercase());
    }
    out
}

fn stage(kind: shaderc::ShaderKind) -> &'static str {
    match kind {
        shaderc::ShaderKind::Vertex => "VERTEX",
        shaderc::ShaderKind::Fragment => "FRAGMENT",
        _ => "COMPUTE",
    }
}

fn generate(variants: &[Variant]) -> Result<String, String> {
    let mut code = format!("// Generated by build.rs; GLSL compiled by glslang through {}.\n\n", shaderc_link::path_taken());
    code.push_str("pub static VARIANTS: &[ShaderVariant] = &[\n");
    for v in variants {
        let r = &v.reflection;
        let _ = writeln!(
            code,
            "    ShaderVariant {{\n        name: {:?},\n        stage: vk::ShaderStageFlags::{},",
            v.name,
            stage(v.kind)
        );
        let _ = writeln!(code, "        spirv: include_bytes!({:?}),", v.spv.display().to_string());
        let capabilities: Vec<String> = v.capabilities.iter().map(|c| format!("SpirvCapability::{c}")).collect();
        let _ = writeln!(code, "        capabilities: &[{}],", capabilities.join(", "));
        let _ = writeln!(code, "        local_size_id: {},", v.local_size_id);
        code.push_str("        bindings: &[\n");
        for Binding { binding, kind, name, format, uniform_bytes, count } in &r.bindings {
            let format = format.as_ref().map_or("None".to_string(), |f| format!("Some(vk::Format::{f})"));
            let bytes = uniform_bytes.map_or("None".to_string(), |b| format!("Some({b})"));
            let _ = writeln!(code, "            BindingInfo {{ binding: {binding}, kind: DescriptorKind::{kind}, name: {name:?}, image_format: {format}, uniform_bytes: {bytes}, count: {count} }},");
        }
        code.push_str("        ],\n");
        let _ = writeln!(
            code,
            "        push_constants: {},",
            r.push.as_ref().map_or("None".to_string(), |b| format!("Some({})", block_code(b)))
        );
        let spec: Vec<String> = r.spec.iter().map(|(id, name)| format!("({id}, {name:?})")).collect();
        let _ = writeln!(code, "        spec_constants: &[{}],", spec.join(", "));
        let inputs: Vec<String> = r.inputs.iter().map(|(loc, name, f)| format!("({loc}, {name:?}, vk::Format::{f})")).collect();
        let _ = writeln!(code, "        vertex_inputs: &[{}],", inputs.join(", "));
        let workgroup = r.workgroup.map_or("None".to_string(), |dims| {
            let dims: Vec<String> = dims
                .iter()
                .map(|(size, spec)| match spec {
                    Some(id) => format!("WorkgroupDim::Spec {{ id: {id}, default: {size} }}"),
                    None => format!("WorkgroupDim::Fixed({size})"),
                })
                .collect();
            format!("Some([{}])", dims.join(", "))
        });
        let _ = writeln!(code, "        workgroup: {workgroup},");
        let structs: Vec<String> = r.structs.iter().map(block_code).collect();
        let _ = writeln!(code, "        structs: &[{}],\n    }},", structs.join(", "));
    }
    code.push_str("];\n\n");

    // Binding constants per shader file: one name, one binding number and kind in every variant.
    let mut files: BTreeMap<&str, BTreeMap<String, Binding>> = BTreeMap::new();
    for v in variants {
        let names = files.entry(v.file).or_default();
        for b in &v.reflection.bindings {
            match names.get(&b.name) {
                Some(k) if (k.binding, k.kind) != (b.binding, b.kind) => {
                    let (name, kind, binding) = (&b.name, b.kind, b.binding);
                    return Err(format!(
                        "{}: binding {name} is {} {} in one variant and {kind} {binding} in {}",
                        v.file, k.kind, k.binding, v.name
                    ));
                }
                _ => {
                    names.insert(b.name.clone(), b.clone());
                }
            }
        }
    }
    // `examples/minimal.comp` → `examples_minimal_comp`.
    let mut modules: BTreeMap<String, &str> = BTreeMap::new();
    for (file, names) in files.iter().filter(|(_, names)| !names.is_empty()) {
        let module = file.replace(['.', '/'], "_");
        if let Some(other) = modules.insert(module.clone(), file) {
            return Err(format!("{other} and {file} would both be the binding module {module}"));
        }
        let _ = writeln!(
            code,
            "/// The descriptor bindings `glsl/{file}` declares, by their GLSL names.\npub mod {module} {{\n    use super::*;"
        );
        for (name, Binding { binding, kind, uniform_bytes, count, .. }) in names {
            let value = match (*kind, uniform_bytes) {
                ("UniformBuffer", Some(b)) => format!("UniformBuffer {{ binding: {binding}, bytes: {b} }}"),
                ("SampledImages", _) => format!("SampledImages {{ binding: {binding}, count: {count} }}"),
                _ => format!("{kind} {{ binding: {binding} }}"),
            };
            let _ = writeln!(code, "    /// `{name}`\n    pub const {}: {kind} = {value};", constant_name(name));
        }
        code.push_str("}\n\n");
    }

    // Specialisation ids by name: one id per name and one name per id across all shaders.
    let mut ids: BTreeMap<String, u32> = BTreeMap::new();
    let mut names: BTreeMap<u32, String> = BTreeMap::new();
    for v in variants {
        let workgroup_ids =
            v.reflection.workgroup.iter().flatten().zip(["WORKGROUP_SIZE_X", "WORKGROUP_SIZE_Y", "WORKGROUP_SIZE_Z"]);
        let workgroup = workgroup_ids.filter_map(|((_, spec), name)| spec.map(|id| (id, name.to_string())));
        for (id, name) in v.reflection.spec.iter().cloned().chain(workgroup) {
            if ids.get(&name).is_some_and(|&i| i != id) || names.get(&id).is_some_and(|n| *n != name) {
                return Err(format!("specialisation constant {name} (id {id}) in {} contradicts another shader", v.name));
            }
            ids.insert(name.clone(), id);
            names.insert(id, name);
        }
    }
    code.push_str("/// Specialisation constant ids, by their GLSL names (the same id in every shader that declares one).\npub mod spec {\n    use super::SpecId;\n");
    for (name, id) in &ids {
        let _ = writeln!(code, "    pub const {name}: SpecId = SpecId({id});");
    }
    code.push_str("}\n");
    Ok(code)
}

fn block_code(b: &Block) -> String {
    let members: Vec<String> = b.members.iter().map(|(n, o, s)| format!("({n:?}, {o}, {s})")).collect();
    format!("BlockInfo {{ name: {:?}, bytes: {}, members: &[{}] }}", b.name, b.bytes, members.join(", "))
}
