// material_inputs.glsl — what the MATERIAL_INPUTS_ON shaders read of a material beyond its factors:
// its texture slots (with KHR_texture_transform) and alpha, from the MaterialInputs buffer, sampled
// from the draw's `material_textures`: the vertex stage reads the buffer (pass_material_inputs), the
// fragment stage samples (SLOT_TEXEL, mapped_normal).
//
//   tint  = baseColorTexture.rgb × COLOR_0.rgb    multiplies kd (and ka when ka follows kd)
//   glow  = emissiveTexture.rgb                   multiplies ke
//   alpha = baseColorFactor.a × baseColorTexture.a × COLOR_0.a; MASK discards alpha < alphaCutoff
//   normal map: N' = normalize(x·T + y·B + z·N), (x, y, z) = (2t − 1) × (scale, scale, 1),
//               B = (N × T) · tangent.w                                        (glTF 2.0 §3.9.3)

#ifndef ILLUME_MATERIAL_INPUTS_GLSL
#define ILLUME_MATERIAL_INPUTS_GLSL

// std430, 48 bytes; mirrored by GpuTextureSlot in src/gpu/types.rs (checked by tests/shader_interface.rs).
struct TextureSlot {
    vec4 s;          // xyz: the transform's first row, u' = s.x·u + s.y·v + s.z; w: a normal map's scale
    vec4 t;          // xyz: its second row (v')
    uvec4 which;     // x: the scene's texture, or NO_TEXTURE; y: the TEXCOORD set (0 or 1)
};

// std430, 160 bytes; mirrored by GpuMaterialInputs in src/gpu/types.rs.
struct MaterialInputs {
    TextureSlot base;
    TextureSlot emissive;
    TextureSlot normal;
    vec4 alpha;      // x: baseColorFactor.a; y: the MASK cutoff, or -1 (nothing discarded)
};

// The stage interface, written per vertex and read per fragment: each slot's uv already through
// its TEXCOORD set and transform (an affine map, so transforming before interpolation is exact),
// and, flat, what is the same over a draw. Per-material numbers thus cost a buffer read per vertex,
// not per fragment (where lavapipe gathers them lane by lane). The including shader defines
// VARYING as `out` (vertex stage) or `in` (fragment stage).
#ifdef VARYING
layout(location = 3) VARYING vec4 v_uv_base_glow;     // xy: the base colour slot's uv; zw: the emissive slot's
layout(location = 4) VARYING vec2 v_uv_normal;        // the normal map slot's uv
layout(location = 5) VARYING vec4 v_color;            // COLOR_0
layout(location = 6) VARYING vec4 v_tangent;          // world space; w: the bitangent's sign
layout(location = 8) flat VARYING uvec4 v_textures;   // xyz: base, emissive, normal texture, or NO_TEXTURE
layout(location = 9) flat VARYING vec4 v_alpha;       // x: baseColorFactor.a; y: the MASK cutoff, or -1; z: the normal map's scale
#endif

// Vertex stage: the including shader defines MATERIAL_INPUTS_BINDING, its binding's number.
#ifdef MATERIAL_INPUTS_BINDING
layout(std430, set = 0, binding = MATERIAL_INPUTS_BINDING) readonly buffer MaterialInputsBuffer { MaterialInputs material_inputs[]; };

vec2 slot_uv(TextureSlot slot, vec2 uv0, vec2 uv1) {
    vec3 uv = vec3(slot.which.y == 0u ? uv0 : uv1, 1.0);
    return vec2(dot(slot.s.xyz, uv), dot(slot.t.xyz, uv));
}

// Writes the stage interface for a vertex of `material`.
void pass_material_inputs(uint material, vec2 uv0, vec2 uv1, vec4 color, vec4 tangent) {
    MaterialInputs mi = material_inputs[material];
    v_uv_base_glow = vec4(slot_uv(mi.base, uv0, uv1), slot_uv(mi.emissive, uv0, uv1));
    v_uv_normal = slot_uv(mi.normal, uv0, uv1);
    v_color = color;
    v_tangent = tangent;
    v_textures = uvec4(mi.base.which.x, mi.emissive.which.x, mi.normal.which.x, NO_TEXTURE);
    v_alpha = vec4(mi.alpha.x, mi.alpha.y, mi.normal.s.w, 0.0);
}
#endif

// Fragment stage: the including shader defines TEXTURES_BINDING, its binding's number.
#ifdef TEXTURES_BINDING
// The draw's material's textures (MATERIAL_TEXTURES of them): each draw binds the set of its
// mesh's material, the white texel in a slot without a texture. Indexed by the constant slot
// numbers below only: without shaderSampledImageArrayDynamicIndexing (optional in Vulkan; lavapipe
// lacks it) an array of samplers may be indexed only by constant integral expressions.
layout(set = 0, binding = TEXTURES_BINDING) uniform sampler2D material_textures[MATERIAL_TEXTURES];
#define SLOT_BASE 0
#define SLOT_EMISSIVE 1
#define SLOT_NORMAL 2

// The texel of slot `slot` (SLOT_BASE, SLOT_EMISSIVE, SLOT_NORMAL) at `uv`, filtered as its sampler
// says, or `none` where the material has no texture there. Whether it has is the same for a whole
// draw (one material per mesh range, which scene validation checks), so the implicit derivatives
// stay in uniform control flow.
#define SLOT_TEXEL(slot, uv, none) \
    (v_textures[slot] == NO_TEXTURE ? (none) : texture(material_textures[slot], (uv)))

// The fragment's alpha: baseColorFactor.a × the base texel's alpha × COLOR_0.a.
float fragment_alpha(vec4 base) {
    return v_alpha.x * base.a * v_color.a;
}

// The normal map's perturbation of the unit normal `n` (front side) with the interpolated tangent;
// `n` itself where there is no map, the tangent is parallel to `n`, or the result has no length.
// `bump` is the map's texel.
vec3 mapped_normal(vec4 bump, vec3 n) {
    // Gram-Schmidt: interpolation leaves the tangent off perpendicular to the renormalised normal.
    vec3 T = v_tangent.xyz - n * dot(n, v_tangent.xyz);
    float t2 = dot(T, T);
    if (v_textures.z == NO_TEXTURE || dot(n, n) == 0.0 || t2 == 0.0) return n;
    T *= inversesqrt(t2);
    vec3 B = cross(n, T) * v_tangent.w;
    vec3 t = (2.0 * bump.xyz - 1.0) * vec3(v_alpha.z, v_alpha.z, 1.0);
    vec3 perturbed = t.x * T + t.y * B + t.z * n;
    float p2 = dot(perturbed, perturbed);
    return p2 > 0.0 ? perturbed * inversesqrt(p2) : n;
}
#endif

#endif
