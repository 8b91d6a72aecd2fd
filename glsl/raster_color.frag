#version 460
#extension GL_GOOGLE_include_directive : require
// The colour raster pass's fragment stage: METHOD_FLAT (the triangle's colour by gl_PrimitiveID),
// METHOD_GOURAUD (interpolated vertex colours), METHOD_FORWARD (lighting.glsl per fragment, all lights).
// With MATERIAL_INPUTS_ON, MASK materials are cut out in every method; forward also applies the tint,
// glow and normal map (material_inputs.glsl) per fragment. Flat and Gouraud colours were lit per
// triangle and per vertex with the material's factors: the textures' colours and COLOR_0 do not
// enter them.

#include "lighting.glsl"

layout(push_constant) uniform Frame {
    mat4 view_proj;
    vec4 eye;
    vec4 ambient;
    uvec4 counts;     // y: light count; z: index of the draw's first triangle (flat)
} frame;

layout(std430, set = 0, binding = 0) readonly buffer Colors { vec4 colors[]; };
layout(std430, set = 0, binding = 1) readonly buffer Materials { Material materials[]; };
layout(std430, set = 0, binding = 2) readonly buffer Lights { Light lights[]; };

#if METHOD == METHOD_GOURAUD
layout(location = 0) in vec3 v_front;
layout(location = 1) in vec3 v_back;
#elif METHOD == METHOD_FORWARD
layout(location = 0) in vec3 v_position;
layout(location = 1) in vec3 v_normal;
#endif
layout(location = 2) flat in uint v_material;
#if MATERIAL_INPUTS == MATERIAL_INPUTS_ON
#define VARYING in
#define TEXTURES_BINDING 4
#include "material_inputs.glsl"
#endif

layout(location = 0) out vec4 out_color;

// The blended (alphaMode BLEND) draws: the fragment's alpha goes out with its colour, and the
// pipeline blends it over what is there. Else alpha 1.
layout(constant_id = 19) const bool BLENDED = false;

void main() {
    Material m = materials[v_material];
    bool two_sided = m.ka.w > 0.5;
    // glTF: single-sided materials are back-face culled.
    if (!gl_FrontFacing && !two_sided) discard;
#if MATERIAL_INPUTS == MATERIAL_INPUTS_ON
    vec4 base = SLOT_TEXEL(SLOT_BASE, v_uv_base_glow.xy, vec4(1.0));
#if METHOD == METHOD_FORWARD
    vec4 glow = SLOT_TEXEL(SLOT_EMISSIVE, v_uv_base_glow.zw, vec4(1.0));
    vec4 bump = SLOT_TEXEL(SLOT_NORMAL, v_uv_normal, vec4(0.5, 0.5, 1.0, 1.0));
#endif
    if (fragment_alpha(base) < v_alpha.y) discard;
#if METHOD == METHOD_FORWARD
    vec3 tint = base.rgb * v_color.rgb;
    m.kd.rgb *= tint;
    m.ka.rgb *= m.kd.w > 0.5 ? tint : vec3(1.0);
    m.ke.rgb *= glow.rgb;
#endif
#endif
#if METHOD == METHOD_FLAT
    // gl_PrimitiveID counts from 0 in each draw: the draw's first triangle comes as a push constant.
    uint triangle = frame.counts.z + uint(gl_PrimitiveID);
    vec3 color = colors[COLORS_PER_ELEMENT * triangle + (gl_FrontFacing ? 0u : 1u)].rgb;
#elif METHOD == METHOD_GOURAUD
    vec3 color = gl_FrontFacing ? v_front : v_back;
#else
    float len2 = dot(v_normal, v_normal);
    vec3 N = len2 > 0.0 ? v_normal * inversesqrt(len2) : vec3(0.0);
#if MATERIAL_INPUTS == MATERIAL_INPUTS_ON
    N = mapped_normal(bump, N);
#endif
    if (!gl_FrontFacing) N = -N;
    vec3 color = constant_terms(m, frame.ambient.rgb);
    float dist = length(v_position);
    if (len2 > 0.0 && dist > 0.0) {
        vec3 V = -v_position / dist;
        for (uint i = 0u; i < frame.counts.y; ++i) color += light_contribution(lights[i], m, v_position, N, V);
    }
#endif
    float alpha = 1.0;
#if MATERIAL_INPUTS == MATERIAL_INPUTS_ON
    if (BLENDED) alpha = clamp(fragment_alpha(base), 0.0, 1.0);
#endif
    out_color = vec4(sanitize(color), alpha);
}
