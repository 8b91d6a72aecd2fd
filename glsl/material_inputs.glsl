// material_inputs.glsl — what the MATERIAL_INPUTS_ON shaders read of a material beyond its factors:
// its texture slots (with KHR_texture_transform) and alpha, from the MaterialInputs buffer, sampled
// from the `textures` array. The including shader defines the two bindings' numbers (its own)
// as MATERIAL_INPUTS_BINDING and TEXTURES_BINDING before including this file.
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
    uvec4 which;     // x: index into textures[], or NO_TEXTURE; y: the TEXCOORD set (0 or 1)
};

// std430, 160 bytes; mirrored by GpuMaterialInputs in src/gpu/types.rs.
struct MaterialInputs {
    TextureSlot base;
    TextureSlot emissive;
    TextureSlot normal;
    vec4 alpha;      // x: baseColorFactor.a; y: the MASK cutoff, or -1 (nothing discarded)
};

layout(std430, set = 0, binding = MATERIAL_INPUTS_BINDING) readonly buffer MaterialInputsBuffer { MaterialInputs material_inputs[]; };
layout(set = 0, binding = TEXTURES_BINDING) uniform sampler2D textures[MAX_TEXTURES];

vec2 slot_uv(TextureSlot slot, vec2 uv0, vec2 uv1) {
    vec3 uv = vec3(slot.which.y == 0u ? uv0 : uv1, 1.0);
    return vec2(dot(slot.s.xyz, uv), dot(slot.t.xyz, uv));
}

// The slot's texel (filtered as its sampler says), or `none` for an empty slot. The slot is the
// same for a whole draw (one material per mesh primitive), so the array index is dynamically
// uniform, as Vulkan requires without descriptor indexing.
vec4 sample_slot(TextureSlot slot, vec2 uv0, vec2 uv1, vec4 none) {
    if (slot.which.x == NO_TEXTURE) return none;
    return texture(textures[slot.which.x], slot_uv(slot, uv0, uv1));
}

// The normal map's perturbation of the unit normal `n` (front side) with the vertex tangent
// (xyz: direction, w: the bitangent's sign); `n` itself where the slot is empty, the tangent is
// parallel to `n`, or the result has no length. `bump` is the slot's texel.
vec3 mapped_normal(TextureSlot slot, vec4 bump, vec3 n, vec4 tangent) {
    // Gram-Schmidt: interpolation leaves the tangent off perpendicular to the renormalised normal.
    vec3 T = tangent.xyz - n * dot(n, tangent.xyz);
    float t2 = dot(T, T);
    if (slot.which.x == NO_TEXTURE || dot(n, n) == 0.0 || t2 == 0.0) return n;
    T *= inversesqrt(t2);
    vec3 B = cross(n, T) * tangent.w;
    vec3 t = (2.0 * bump.xyz - 1.0) * vec3(slot.s.w, slot.s.w, 1.0);
    vec3 perturbed = t.x * T + t.y * B + t.z * n;
    float p2 = dot(perturbed, perturbed);
    return p2 > 0.0 ? perturbed * inversesqrt(p2) : n;
}

#endif
