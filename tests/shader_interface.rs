//! The Rust side of the host↔shader interface against what the shaders declare (build.rs reflects
//! every compiled variant): every struct the host writes for a shader — the std430 lights and
//! materials, every push-constant block — matches member by member (name, offset, size) in every
//! variant that declares it; the vertex layout gives every vertex shader its inputs in the formats
//! it declares; and the G-buffer layouts' image formats are the formats the shaders declare.
//! No device is needed: this is about the data build.rs embedded.

use illume::fields;
use illume::gbuffer_layout::{GBufferLayout, NormalEncoding, PositionEncoding, MATERIAL_FORMAT};
use illume::gpu::reflection::{BlockInfo, VARIANTS};
use illume::gpu::{
    CompositeParams, GBufferParams, GpuLight, GpuMaterial, GpuMaterialInputs, GpuTextureSlot, LightingParams, RasterParams,
    SurfaceParams,
};
use illume::options::Named;
use illume::passes::raster::VERTEX_LAYOUT;
use illume::resources::OUTPUT_FORMAT;
use illume::scene::{SurfaceVertex, Vertex};

type Fields = Vec<(&'static str, usize, usize)>;

/// `block` has exactly `fields`, in order, at the same offsets and sizes, and the Rust struct has no
/// bytes the block lacks.
fn check(what: &str, block: &BlockInfo, fields: &Fields, rust_size: usize) {
    let shader: Fields = block.members.to_vec();
    assert_eq!(&shader, fields, "{what}: the GLSL block `{}` and its Rust mirror differ (name, offset, bytes)", block.name);
    assert_eq!(block.bytes, rust_size, "{what}: `{}` is {} bytes in GLSL, {rust_size} in Rust", block.name, block.bytes);
    assert_eq!(
        fields.iter().map(|f| f.2).sum::<usize>(),
        rust_size,
        "{what}: the Rust struct has padding or fields the check does not list"
    );
}

/// Compares a named struct in every variant that declares it; returns how many did.
fn check_struct(name: &str, fields: &Fields, rust_size: usize) -> usize {
    let mut seen = 0;
    for v in VARIANTS {
        for s in v.structs.iter().filter(|s| s.name == name) {
            check(v.name, s, fields, rust_size);
            seen += 1;
        }
    }
    seen
}

/// Compares the push-constant block of every variant of `file`; returns how many had one.
fn check_push(file: &str, fields: &Fields, rust_size: usize) -> usize {
    let variants = VARIANTS.iter().filter(|v| v.name == file || v.name.starts_with(&format!("{file}.")));
    let mut seen = 0;
    for v in variants {
        let block = v.push_constants.unwrap_or_else(|| panic!("{} declares no push constants", v.name));
        check(v.name, &block, fields, rust_size);
        seen += 1;
    }
    seen
}

#[test]
fn buffer_structs_match_every_shader_that_declares_them() {
    let light = fields!(GpuLight { position, direction, intensity, spot, atten, kind });
    let material = fields!(GpuMaterial { ka, kd, ks, ke });
    // Lights: the lighting, tile culling, surface lighting and forward shaders (std430 and, for the
    // unrolled loop, std140 — the same layout for vec4 members).
    // Variants that declare each: 9 lighting and 9 tile culling layouts, 2 surface lighting methods,
    // the forward raster fragment shader; materials also in the 9 G-buffer fragment shaders and
    // every raster fragment shader.
    let (lights, materials) = (9 + 9 + 2 + 1, 9 + 9 + 2 + 3);
    assert!(check_struct("Light", &light, size_of::<GpuLight>()) >= lights);
    assert!(check_struct("Material", &material, size_of::<GpuMaterial>()) >= materials);
    // The material inputs, read per vertex: the 2 textured G-buffer vertex variants (with and without
    // mesh ids) and the 3 textured raster vertex ones (one per method).
    let slot = fields!(GpuTextureSlot { s, t, which });
    assert_eq!(check_struct("TextureSlot", &slot, size_of::<GpuTextureSlot>()), 2 + 3);
    let inputs = fields!(GpuMaterialInputs { base, emissive, normal, alpha });
    assert_eq!(check_struct("MaterialInputs", &inputs, size_of::<GpuMaterialInputs>()), 2 + 3);
    // The surface vertices, read as storage by the six textured surface lighting variants.
    let surface = fields!(SurfaceVertex { uv, color, tangent });
    assert_eq!(check_struct("SurfaceVertex", &surface, size_of::<SurfaceVertex>()), 6);
}

#[test]
fn push_constant_blocks_match_their_rust_structs() {
    let lighting = fields!(LightingParams { ambient, background, size, counts, right, up, back, projection, first_group });
    // 9 layouts, each with and without subgroup operations (and the lighting pass each with and
    // without material inputs).
    assert_eq!(check_push("lighting.comp", &lighting, size_of::<LightingParams>()), 36);
    assert_eq!(check_push("tile_culling.comp", &lighting, size_of::<LightingParams>()), 18);
    let gbuffer = fields!(GBufferParams { view_proj, eye, forward });
    // Without and with mesh ids and material inputs; the fragment shader also per G-buffer layout,
    // and for the G-buffer in two draws the first per layout and the second per mesh ids, each
    // without and with material inputs.
    assert_eq!(check_push("gbuffer.vert", &gbuffer, size_of::<GBufferParams>()), 4);
    assert_eq!(check_push("gbuffer.frag", &gbuffer, size_of::<GBufferParams>()), 36 + 18 + 4);
    let raster = fields!(RasterParams { view_proj, eye, ambient, counts });
    assert_eq!(check_push("raster_color.vert", &raster, size_of::<RasterParams>()), 6);
    assert_eq!(check_push("raster_color.frag", &raster, size_of::<RasterParams>()), 6);
    let surface = fields!(SurfaceParams { eye, ambient, counts });
    // Two methods, each without and with material inputs (COLOR_0), each reading materials and
    // lights from storage buffers, uniform blocks, or materials only from a uniform block.
    assert_eq!(check_push("surface_lighting.comp", &surface, size_of::<SurfaceParams>()), 12);
    let composite = fields!(CompositeParams { first_group });
    assert_eq!(check_push("blend_composite.comp", &composite, size_of::<CompositeParams>()), 1);
}

#[test]
fn the_vertex_layout_gives_every_vertex_shader_its_inputs() {
    // The examples' shaders (glsl/examples/) read vertex layouts of their own.
    let engine = VARIANTS.iter().filter(|v| !v.name.starts_with("examples/"));
    let vertex_shaders: Vec<_> = engine.filter(|v| v.stage == ash::vk::ShaderStageFlags::VERTEX).collect();
    assert_eq!(vertex_shaders.len(), 10, "four gbuffer.vert and six raster_color.vert variants");
    let [(vertex_stride, _), (surface_stride, _)] = [VERTEX_LAYOUT.buffers[0], VERTEX_LAYOUT.buffers[1]];
    assert_eq!(vertex_stride as usize, size_of::<Vertex>());
    assert_eq!(surface_stride as usize, size_of::<SurfaceVertex>());
    for v in vertex_shaders {
        // Untextured variants (`t0`) read the scene's vertices only, never the surface buffer.
        let textured = v.name.contains("t1");
        for &(location, input, format) in v.vertex_inputs {
            let name = input.strip_prefix("in_").unwrap_or_else(|| panic!("{}: input {input} is not named in_*", v.name));
            let found = VERTEX_LAYOUT.buffers.iter().enumerate().find_map(|(binding, (stride, attributes))| {
                attributes.iter().find(|a| a.0 == name).map(|a| (binding, *stride, a))
            });
            let (binding, stride, (_, offset, f)) = found.unwrap_or_else(|| panic!("{}: no vertex attribute {name}", v.name));
            assert_eq!(*f, format, "{}: {input} at location {location}", v.name);
            assert!(*offset as usize + 4 <= stride as usize, "{}: {name} lies outside the vertex", v.name);
            assert!(textured || binding == 0, "{}: an untextured variant reads the surface input {name}", v.name);
        }
    }
}

#[test]
fn gbuffer_formats_are_the_formats_the_shaders_declare() {
    let image_format = |variant: &str, binding: &str| {
        let v = VARIANTS.iter().find(|v| v.name == variant).unwrap_or_else(|| panic!("no variant {variant}"));
        v.bindings.iter().find(|b| b.name == binding).and_then(|b| b.image_format)
    };
    for &position in PositionEncoding::ALL {
        for &normal in NormalEncoding::ALL {
            let layout = GBufferLayout { position, normal };
            let [p, n] = layout.axes();
            for &g in illume::gpu::interface::subgroups::ALL {
                for &t in illume::gpu::interface::material_inputs::ALL {
                    let lighting = illume::gpu::interface::variant_name("lighting.comp", &[p, n, ('g', g), ('t', t)]);
                    assert_eq!(image_format(&lighting, "g_position"), Some(layout.position_format()), "{lighting}");
                    assert_eq!(image_format(&lighting, "g_normal"), Some(layout.normal_format()), "{lighting}");
                    assert_eq!(image_format(&lighting, "g_material"), Some(MATERIAL_FORMAT), "{lighting}");
                    assert_eq!(image_format(&lighting, "out_color"), Some(OUTPUT_FORMAT), "{lighting}");
                    // The material inputs are sampled images (read with texelFetch: no format declared).
                    let v = VARIANTS.iter().find(|v| v.name == lighting).unwrap();
                    let sampled = (t == illume::gpu::interface::material_inputs::ON)
                        .then_some(illume::gpu::reflection::DescriptorKind::SampledImage);
                    for name in ["g_tint", "g_glow"] {
                        assert_eq!(v.bindings.iter().find(|b| b.name == name).map(|b| b.kind), sampled, "{lighting} {name}");
                    }
                }
                let culling = illume::gpu::interface::variant_name("tile_culling.comp", &[p, n, ('g', g)]);
                assert_eq!(image_format(&culling, "g_position"), Some(layout.position_format()), "{culling}");
            }
        }
    }
}

#[test]
fn only_the_subgroup_variants_declare_subgroup_operations_and_only_flat_needs_geometry() {
    use illume::gpu::reflection::SpirvCapability as C;
    let subgroup = |c: &C| matches!(c, C::GroupNonUniform | C::GroupNonUniformArithmetic | C::GroupNonUniformBallot);
    let engine: Vec<_> = VARIANTS.iter().filter(|v| !v.name.starts_with("examples/")).collect();
    for v in &engine {
        let uses_subgroups = v.name.ends_with("g1") || v.name.contains("g1t");
        assert_eq!(v.capabilities.iter().any(subgroup), uses_subgroups, "{}: {:?}", v.name, v.capabilities);
        // In-pass culling's reduction is the lighting pass's alone; the tile culling pass broadcasts only.
        let arithmetic = v.capabilities.contains(&C::GroupNonUniformArithmetic);
        assert_eq!(arithmetic, uses_subgroups && v.name.starts_with("lighting.comp"), "{}", v.name);
        // gl_PrimitiveID: the flat raster fragment shader only (method code 0).
        let flat = v.name.starts_with("raster_color.frag.m0");
        assert_eq!(v.capabilities.contains(&C::Geometry), flat, "{}", v.name);
    }
    // Without subgroups: 9 tile culling layouts, and 9 lighting layouts with and without material inputs.
    let without = |v: &&&illume::gpu::reflection::ShaderVariant| v.name.ends_with("g0") || v.name.contains("g0t");
    assert_eq!(engine.iter().filter(without).count(), 9 + 18);
}
