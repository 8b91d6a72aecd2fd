#version 460
#extension GL_GOOGLE_include_directive : require
// The colour raster pass's vertex stage, shared by three methods (METHOD): METHOD_FLAT, METHOD_GOURAUD,
// METHOD_FORWARD (per-fragment lighting in one pass, the baseline the deferred path is compared with);
// with MATERIAL_INPUTS_ON, the material's texture slots, COLOR_0 and the tangent go on to the
// fragment stage (material_inputs.glsl).

#include "interface.glsl"

layout(location = 0) in vec3 in_position;
#if METHOD == METHOD_FORWARD
layout(location = 1) in vec3 in_normal;
#endif
layout(location = 2) in uint in_material;
#if MATERIAL_INPUTS == MATERIAL_INPUTS_ON
layout(location = 3) in vec2 in_uv0;
layout(location = 4) in vec2 in_uv1;
layout(location = 5) in vec4 in_color;
layout(location = 6) in vec4 in_tangent;
#endif

layout(push_constant) uniform Frame {
    mat4 view_proj;   // projection × camera rotation (positions are camera-relative)
    vec4 eye;
    vec4 ambient;
    uvec4 counts;     // y: light count; z: first triangle of the draw (flat)
} frame;

#if METHOD == METHOD_GOURAUD
layout(std430, set = 0, binding = 0) readonly buffer Colors { vec4 colors[]; };
layout(location = 0) out vec3 v_front;
layout(location = 1) out vec3 v_back;
#elif METHOD == METHOD_FORWARD
layout(location = 0) out vec3 v_position;
layout(location = 1) out vec3 v_normal;
#endif
layout(location = 2) flat out uint v_material;
#if MATERIAL_INPUTS == MATERIAL_INPUTS_ON
#define VARYING out
#define MATERIAL_INPUTS_BINDING 3
#include "material_inputs.glsl"
#endif

void main() {
    vec3 p = in_position - frame.eye.xyz;
#if METHOD == METHOD_GOURAUD
    v_front = colors[COLORS_PER_ELEMENT * gl_VertexIndex].rgb;
    v_back = colors[COLORS_PER_ELEMENT * gl_VertexIndex + 1].rgb;
#elif METHOD == METHOD_FORWARD
    v_position = p;
    v_normal = in_normal;
#endif
    v_material = in_material;
#if MATERIAL_INPUTS == MATERIAL_INPUTS_ON
    pass_material_inputs(in_material, in_uv0, in_uv1, in_color, in_tangent);
#endif
    gl_Position = frame.view_proj * vec4(p, 1.0);
}
