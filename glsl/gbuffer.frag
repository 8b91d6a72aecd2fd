#version 460
#extension GL_GOOGLE_include_directive : require
// G-buffer pass, fragment stage: store what the lighting pass needs and nothing else — the
// camera-relative position, the renormalised interpolated normal, and the material index; with
// MATERIAL_INPUTS_ON also the pixel's tint and glow (material_inputs.glsl), the normal perturbed by
// the normal map, and MASK materials' cut-outs. GBUFFER_OUTPUTS says which attachments this draw
// writes: all of them, or (a device with too few colour attachments for one draw) the first of two
// passes (position, normal, material) or the second (tint and glow, mesh ids), which discards
// exactly the fragments the first does.

#include "lighting.glsl"
#if GBUFFER_OUTPUTS == GBUFFER_OUTPUTS_SURFACE
// The second pass has no position or normal encoding.
#define WRITES_GEOMETRY 0
#else
#include "gbuffer_encoding.glsl"
#define WRITES_GEOMETRY 1
#endif
#define WRITES_SURFACE (MATERIAL_INPUTS == MATERIAL_INPUTS_ON && GBUFFER_OUTPUTS != GBUFFER_OUTPUTS_GEOMETRY)

layout(location = 0) in vec3 v_position;
layout(location = 1) in vec3 v_normal;
layout(location = 2) flat in uint v_material;
#if MESH_IDS == MESH_IDS_ON
layout(location = 7) flat in uint v_mesh;
#endif

layout(std430, set = 0, binding = 0) readonly buffer Materials { Material materials[]; };
#if MATERIAL_INPUTS == MATERIAL_INPUTS_ON
#define VARYING in
#define TEXTURES_BINDING 2
#include "material_inputs.glsl"
#endif

layout(push_constant) uniform Frame {
    mat4 view_proj;
    vec4 eye;
    vec4 forward;     // the camera's unit viewing direction
} frame;

// The colour attachments, in the order GBufferPass::record lists them.
#if WRITES_GEOMETRY
layout(location = 0) out vec4 out_position;
layout(location = 1) out vec4 out_normal;
layout(location = 2) out uint out_material;
#endif
#if WRITES_GEOMETRY
#define SURFACE_LOCATION 3
#else
#define SURFACE_LOCATION 0
#endif
#if WRITES_SURFACE
layout(location = SURFACE_LOCATION) out vec4 out_tint;
layout(location = SURFACE_LOCATION + 1) out vec4 out_glow;
#define MESH_IDS_LOCATION (SURFACE_LOCATION + 2)
#else
#define MESH_IDS_LOCATION SURFACE_LOCATION
#endif
#if MESH_IDS == MESH_IDS_ON
// The mesh AOV's attachment (cleared to NO_GEOMETRY like the material word), after the others.
layout(location = MESH_IDS_LOCATION) out uint out_mesh;
#endif

void main() {
    // Interpolation shortens normals between differing vertex normals: renormalise (Phong 1975).
    float len2 = dot(v_normal, v_normal);
    vec3 n = len2 > 0.0 ? v_normal * inversesqrt(len2) : vec3(0.0);
    bool two_sided = materials[v_material].ka.w > 0.5;
    // glTF: single-sided materials are back-face culled (uniform over the triangle, so no texture
    // read below loses its derivatives to it).
    if (!gl_FrontFacing && !two_sided) discard;
#if MATERIAL_INPUTS == MATERIAL_INPUTS_ON
    // Every texture is read before the alpha test discards: implicit derivatives need the whole quad.
    vec4 base = SLOT_TEXEL(SLOT_BASE, v_uv_base_glow.xy, vec4(1.0));
    vec4 glow = SLOT_TEXEL(SLOT_EMISSIVE, v_uv_base_glow.zw, vec4(1.0));
    vec4 bump = SLOT_TEXEL(SLOT_NORMAL, v_uv_normal, vec4(0.5, 0.5, 1.0, 1.0));
    if (fragment_alpha(base) < v_alpha.y) discard;
    // Back faces of two-sided materials: the whole tangent frame turns with the normal.
    n = mapped_normal(bump, n) * (gl_FrontFacing ? 1.0 : -1.0);
#if WRITES_SURFACE
    out_tint = vec4(base.rgb * v_color.rgb, 1.0);
    out_glow = vec4(glow.rgb, 1.0);
#endif
#else
    if (!gl_FrontFacing) n = -n;
#endif
#if WRITES_GEOMETRY
    out_position = encode_position(v_position, frame.forward.xyz);
    out_normal = encode_normal(n);
    // NO_NORMAL_BIT: no usable normal (zero-length or missing), so the lighting pass gives the surface
    // the constant terms only. The clear value NO_GEOMETRY marks pixels without geometry.
    out_material = v_material | (len2 > 0.0 ? 0u : NO_NORMAL_BIT);
#endif
#if MESH_IDS == MESH_IDS_ON
    out_mesh = v_mesh;
#endif
}
