//! Every number that both the Rust side and the GLSL side use, defined once, here.
//!
//! build.rs includes this file (`#[path]`) and writes [`glsl_header`]'s text to `interface.glsl`,
//! which the shaders include; Rust uses the constants directly. So this file is plain Rust with no
//! dependencies. What goes the other way — descriptor bindings, push-constant blocks,
//! specialisation-constant ids, struct layouts, vertex inputs — the GLSL declares and build.rs
//! reflects from the SPIR-V (see `src/gpu/reflection.rs`), so nothing is written down twice.

/// Tiled culling works on `TILE` × `TILE` pixel tiles (the lighting pass's workgroup with culling).
pub const TILE: u32 = 16;

/// The most lights the lighting pass's unrolled loop takes (with culling, only frames of at most
/// `CULL_MIN_LIGHTS` lights unroll; see `LightLoop::choose`).
pub const UNROLLED_MAX_LIGHTS: u32 = 64;

/// The lights of the lighting pass's uniform-buffer view of the light buffer (its `few_lights`
/// array: 170 × 96 bytes = 16 320, under the 16 KiB every device allows): the unrolled loop reads
/// the first [`UNROLLED_MAX_LIGHTS`], a scene with at most this many lights has every loop read it.
pub const UNIFORM_LIGHTS: u32 = 170;

/// A scene with at most this many materials has the lighting pass read them from a uniform buffer
/// (its `few_materials` array: 256 × 64 bytes = 16 KiB, the maxUniformBufferRange every device allows).
pub const UNIFORM_MATERIALS: u32 = 256;

/// The most textures a scene uploads, the white texel included: a scene may use one fewer (each a
/// glTF texture in one colour space). A draw binds only its material's [`MATERIAL_TEXTURES`], so
/// no device limit depends on this number.
pub const MAX_TEXTURES: u32 = 16;

/// The texture array a material-input draw samples (`material_textures[MATERIAL_TEXTURES]` in
/// material_inputs.glsl): its material's base colour, emissive and normal map textures, in that
/// order, the white texel in a slot without one. Indexed by constants only: an array of samplers
/// indexed otherwise needs shaderSampledImageArrayDynamicIndexing, which not every device has.
pub const MATERIAL_TEXTURES: u32 = 3;

/// A material's texture slot without a texture (`TextureSlot.which.x`).
pub const NO_TEXTURE: u32 = u32::MAX;

/// Entries of the shared-memory light list of in-pass tiled culling (`Culling::InPass`).
pub const SHARED_TILE_LIGHTS: u32 = 1024;

/// Words before a tile's entries in the tile-list buffer: its point count and its spot count.
pub const TILE_LIST_HEADER_WORDS: u32 = 2;

/// The lit rectangle's origin is pushed as one word: x | y << RECT_ORIGIN_SHIFT (images are at most
/// 2^16 wide).
pub const RECT_ORIGIN_SHIFT: u32 = 16;

/// Colours the surface lighting pass writes per vertex or triangle: front side, back side.
pub const COLORS_PER_ELEMENT: u32 = 2;

/// `Light.kind.x` (lighting.glsl), `GpuLight::kind[0]`.
pub mod light_kind {
    pub const POINT: u32 = 0;
    pub const SPOT: u32 = 1;
    pub const DIRECTIONAL: u32 = 2;
}

/// `Light.kind.y`: the distance attenuation form.
pub mod attenuation {
    pub const KHR: u32 = 0;
    pub const POLYNOMIAL: u32 = 1;
}

/// `Light.kind.z`: the spot falloff.
pub mod falloff {
    pub const SMOOTH: u32 = 0;
    pub const EXPONENT: u32 = 1;
}

/// Values of the lighting pass's CULLING specialisation constant.
pub mod culling {
    /// Every light for every pixel.
    pub const NONE: u32 = 0;
    /// The tile's lists from the tile culling pass.
    pub const TILE_PASS: u32 = 1;
    /// The lists built by the lighting pass's workgroup in shared memory.
    pub const IN_PASS: u32 = 2;
}

/// Values of the SPECULAR_MODEL specialisation constant.
pub mod specular {
    pub const BLINN_PHONG: u32 = 0;
    pub const PHONG: u32 = 1;
}

/// The G-buffer's material word (R32_UINT): the material index, with two reserved patterns.
pub mod material_word {
    /// The clear value: no geometry at this pixel; the lighting pass writes the background.
    pub const NO_GEOMETRY: u32 = u32::MAX;
    /// Set on a surface without a usable normal (zero-length or missing): ambient light only.
    pub const NO_NORMAL_BIT: u32 = 1 << 31;

    pub fn is_geometry(word: u32) -> bool {
        word != NO_GEOMETRY
    }

    pub fn has_normal(word: u32) -> bool {
        word & NO_NORMAL_BIT == 0
    }

    pub fn material(word: u32) -> u32 {
        word & !NO_NORMAL_BIT
    }
}

/// The POSITION_ENCODING macro of the G-buffer shader variants (gbuffer_encoding.glsl).
pub mod position_encoding {
    /// Camera-relative xyz in RGBA32F.
    pub const F32: u32 = 0;
    /// Camera-relative xyz in RGBA16F.
    pub const F16: u32 = 1;
    /// View depth in R32F; the position is rebuilt from the pixel's ray.
    pub const DEPTH: u32 = 2;
    pub const ALL: &[u32] = &[F32, F16, DEPTH];
}

/// The NORMAL_ENCODING macro of the G-buffer shader variants.
pub mod normal_encoding {
    /// xyz in RGBA16F.
    pub const F16: u32 = 0;
    /// xyz in RGBA32F.
    pub const F32: u32 = 1;
    /// Octahedral map in RG16_SNORM.
    pub const OCT16: u32 = 2;
    pub const ALL: &[u32] = &[F16, F32, OCT16];
}

/// The MESH_IDS macro of the G-buffer pass's variants: whether it also writes each pixel's mesh
/// primitive instance (the draw's first instance) into a fourth attachment, for the mesh AOV.
pub mod mesh_ids {
    pub const OFF: u32 = 0;
    pub const ON: u32 = 1;
    pub const ALL: &[u32] = &[OFF, ON];
}

/// The GBUFFER_OUTPUTS macro of the G-buffer fragment variants: which attachments one draw writes.
/// A device that allows fewer colour attachments than the G-buffer has draws it in two passes
/// (src/passes/gbuffer.rs).
pub mod gbuffer_outputs {
    /// Every attachment, in one pass.
    pub const ALL: u32 = 0;
    /// Position, normal, material word, with depth: the first of two passes.
    pub const GEOMETRY: u32 = 1;
    /// Tint and glow (with material inputs) and mesh ids (with MESH_IDS_ON): the second pass, at
    /// the depth the first wrote.
    pub const SURFACE: u32 = 2;
}

/// The METHOD macro of the surface lighting and colour raster shader variants.
/// `MATERIAL_INPUTS`: whether the G-buffer, lighting and colour raster shaders read the scene's
/// per-vertex surface inputs and textures (`Scene::surface`). Scenes of factors alone use OFF, the
/// same shaders as before textures existed.
pub mod material_inputs {
    pub const OFF: u32 = 0;
    pub const ON: u32 = 1;
    pub const ALL: &[u32] = &[OFF, ON];
}

pub mod method {
    pub const FLAT: u32 = 0;
    pub const GOURAUD: u32 = 1;
    /// Per-fragment lighting in the raster pass (raster_color only).
    pub const FORWARD: u32 = 2;
    pub const SURFACE: &[u32] = &[FLAT, GOURAUD];
    pub const RASTER: &[u32] = &[FLAT, GOURAUD, FORWARD];
}

/// The SURFACE_FETCH macro of the surface lighting variants: where they read materials and lights.
pub mod surface_fetch {
    /// Storage buffers: any number of them.
    pub const STORAGE: u32 = 0;
    /// Uniform blocks of the first UNIFORM_MATERIALS and UNIFORM_LIGHTS: two storage buffers fewer.
    pub const UNIFORM: u32 = 1;
    /// A uniform block of the first UNIFORM_MATERIALS, the lights from a storage buffer.
    pub const UNIFORM_MATERIALS: u32 = 2;
    pub const ALL: &[u32] = &[STORAGE, UNIFORM, UNIFORM_MATERIALS];
}

/// The SUBGROUPS macro of the lighting and tile culling shader variants.
pub mod subgroups {
    /// No subgroup operations: lights and tile-list words loaded per invocation, in-pass culling
    /// compiled out (for devices without subgroup ballot in compute shaders).
    pub const NONE: u32 = 0;
    /// subgroupBroadcastFirst for subgroup-uniform loads (ballot) and, in the lighting pass,
    /// in-pass culling's subgroupMin/Max (arithmetic).
    pub const USED: u32 = 1;
    pub const ALL: &[u32] = &[NONE, USED];
}

/// The scene's vertex record (`Vertex` in src/scene/mod.rs, checked at compile time there) as the
/// surface lighting pass reads it from a float array (std430 would pad a vec3 to 16 bytes): offsets
/// in 4-byte words.
pub mod vertex {
    pub const WORDS: u32 = 7;
    pub const POSITION: u32 = 0;
    pub const NORMAL: u32 = 3;
    pub const MATERIAL: u32 = 6;
}

/// A shader variant's name: the GLSL file and its macro values, e.g. `lighting.comp.p2n2`,
/// `raster_color.frag.m1` (`axes`: the letter standing for each macro, and its value).
pub fn variant_name(file: &str, axes: &[(char, u32)]) -> String {
    if axes.is_empty() {
        return file.to_string();
    }
    let suffix: String = axes.iter().map(|(letter, value)| format!("{letter}{value}")).collect();
    format!("{file}.{suffix}")
}

/// The text of `interface.glsl`: the constants above as GLSL. Sizes are plain integers (they are
/// used as array sizes and loop bounds with ints and uints alike); codes and bit patterns are uints.
pub fn glsl_header() -> String {
    let sizes: &[(&str, u32)] = &[
        ("TILE", TILE),
        ("UNROLLED_MAX_LIGHTS", UNROLLED_MAX_LIGHTS),
        ("UNIFORM_LIGHTS", UNIFORM_LIGHTS),
        ("UNIFORM_MATERIALS", UNIFORM_MATERIALS),
        ("SHARED_TILE_LIGHTS", SHARED_TILE_LIGHTS),
        ("TILE_LIST_HEADER_WORDS", TILE_LIST_HEADER_WORDS),
        ("COLORS_PER_ELEMENT", COLORS_PER_ELEMENT),
        ("RECT_ORIGIN_SHIFT", RECT_ORIGIN_SHIFT),
        ("POSITION_F32", position_encoding::F32),
        ("POSITION_F16", position_encoding::F16),
        ("POSITION_DEPTH", position_encoding::DEPTH),
        ("NORMAL_F16", normal_encoding::F16),
        ("NORMAL_F32", normal_encoding::F32),
        ("NORMAL_OCT16", normal_encoding::OCT16),
        ("MESH_IDS_OFF", mesh_ids::OFF),
        ("MESH_IDS_ON", mesh_ids::ON),
        ("GBUFFER_OUTPUTS_ALL", gbuffer_outputs::ALL),
        ("GBUFFER_OUTPUTS_GEOMETRY", gbuffer_outputs::GEOMETRY),
        ("GBUFFER_OUTPUTS_SURFACE", gbuffer_outputs::SURFACE),
        ("MATERIAL_INPUTS_OFF", material_inputs::OFF),
        ("MATERIAL_INPUTS_ON", material_inputs::ON),
        ("MATERIAL_TEXTURES", MATERIAL_TEXTURES),
        ("SURFACE_FETCH_STORAGE", surface_fetch::STORAGE),
        ("SURFACE_FETCH_UNIFORM", surface_fetch::UNIFORM),
        ("SURFACE_FETCH_UNIFORM_MATERIALS", surface_fetch::UNIFORM_MATERIALS),
        ("SUBGROUPS_NONE", subgroups::NONE),
        ("SUBGROUPS_USED", subgroups::USED),
        ("METHOD_FLAT", method::FLAT),
        ("METHOD_GOURAUD", method::GOURAUD),
        ("METHOD_FORWARD", method::FORWARD),
        ("VERTEX_WORDS", vertex::WORDS),
        ("VERTEX_POSITION", vertex::POSITION),
        ("VERTEX_NORMAL", vertex::NORMAL),
        ("VERTEX_MATERIAL", vertex::MATERIAL),
    ];
    let codes: &[(&str, u32)] = &[
        ("LIGHT_POINT", light_kind::POINT),
        ("LIGHT_SPOT", light_kind::SPOT),
        ("LIGHT_DIRECTIONAL", light_kind::DIRECTIONAL),
        ("ATTENUATION_KHR", attenuation::KHR),
        ("ATTENUATION_POLYNOMIAL", attenuation::POLYNOMIAL),
        ("FALLOFF_SMOOTH", falloff::SMOOTH),
        ("FALLOFF_EXPONENT", falloff::EXPONENT),
        ("CULLING_NONE", culling::NONE),
        ("CULLING_TILE_PASS", culling::TILE_PASS),
        ("CULLING_IN_PASS", culling::IN_PASS),
        ("SPECULAR_BLINN_PHONG", specular::BLINN_PHONG),
        ("SPECULAR_PHONG", specular::PHONG),
        ("NO_GEOMETRY", material_word::NO_GEOMETRY),
        ("NO_NORMAL_BIT", material_word::NO_NORMAL_BIT),
        ("NO_TEXTURE", NO_TEXTURE),
    ];
    let mut text = String::from(
        "// interface.glsl — generated by build.rs from src/gpu/interface.rs, where each value is defined\n\
         // and documented. Do not edit; change the Rust file.\n\
         #ifndef ILLUME_INTERFACE_GLSL\n#define ILLUME_INTERFACE_GLSL\n",
    );
    for (name, value) in sizes {
        text.push_str(&format!("#define {name} {value}\n"));
    }
    for (name, value) in codes {
        text.push_str(&format!("#define {name} {value:#x}u\n"));
    }
    text.push_str("#endif\n");
    text
}
