#version 460
#extension GL_GOOGLE_include_directive : require
// Lighting at mesh elements instead of pixels, for the two methods that light before rasterising:
//   METHOD_GOURAUD: one invocation per vertex, at the vertex position with the vertex normal
//                   (Gouraud 1971); the rasteriser interpolates the result.
//   METHOD_FLAT:    one invocation per triangle, at its centroid with its face normal
//                       (normalize((b − a) × (c − a)), counter-clockwise front as in glTF).
// Each element gets two colours: for its front side and, for two-sided materials, its back side
// (normal flipped). The equation itself is lighting.glsl's, shared with the per-pixel pass.
// With MATERIAL_INPUTS_ON, COLOR_0 multiplies kd (and ka when ka follows kd): the vertex's colour, or
// for a triangle the colour at its centroid (the mean of its corners'). Textures vary within a
// triangle and do not enter (docs/materials.md).

#include "lighting.glsl"

layout(local_size_x = 64, local_size_y = 1, local_size_z = 1) in;

layout(std430, set = 0, binding = 0) readonly buffer Vertices { float vertex_data[]; };
#if METHOD == METHOD_FLAT
layout(std430, set = 0, binding = 1) readonly buffer Indices { uint indices[]; };
#endif
// Materials and lights from storage buffers (SURFACE_FETCH_STORAGE) or, for devices of fewer
// storage buffers per stage than that takes (Vulkan guarantees 4; src/passes/needs.rs), the first
// UNIFORM_MATERIALS materials (SURFACE_FETCH_UNIFORM_MATERIALS) and also the first UNIFORM_LIGHTS
// lights (SURFACE_FETCH_UNIFORM) of the same buffers as uniform blocks (the host pads the buffers to
// that many), as lighting.comp's FewMaterials and FewLights. std140 lays these vec4-only structs out
// as std430 does: the same values.
#if SURFACE_FETCH == SURFACE_FETCH_STORAGE
layout(std430, set = 0, binding = 2) readonly buffer Materials { Material materials[]; };
#else
layout(std140, set = 0, binding = 6) uniform FewMaterials { Material materials[UNIFORM_MATERIALS]; };
#endif
#if SURFACE_FETCH == SURFACE_FETCH_UNIFORM
layout(std140, set = 0, binding = 7) uniform FewLights { Light lights[UNIFORM_LIGHTS]; };
#else
layout(std430, set = 0, binding = 3) readonly buffer Lights { Light lights[]; };
#endif
// COLORS_PER_ELEMENT per element: [2i] front, [2i + 1] back.
layout(std430, set = 0, binding = 4) writeonly buffer Colors { vec4 colors[]; };
#if MATERIAL_INPUTS == MATERIAL_INPUTS_ON
// std430, 48 bytes; mirrored by SurfaceVertex in src/scene/surface.rs (checked by tests/shader_interface.rs).
struct SurfaceVertex {
    vec2 uv[2];      // TEXCOORD_0, TEXCOORD_1
    vec4 color;      // COLOR_0
    vec4 tangent;
};
// Indexed like the vertices (the same window of elements).
layout(std430, set = 0, binding = 5) readonly buffer SurfaceVertices { SurfaceVertex surface[]; };
#endif

layout(push_constant) uniform Params {
    vec4 eye;        // world-space camera position: positions are made camera-relative first
    vec4 ambient;    // rgb: I_a
    uvec4 counts;    // x: elements (vertices or triangles) of this dispatch, y: lights, z: first element,
                     // w: first vertex of the bound vertices (index values count from the buffer's
                     // start; src/passes/windows.rs binds a window of it on devices whose
                     // maxStorageBufferRange is smaller than the scene)
} params;

#include "scene_data.glsl"

vec3 shade(vec3 P, vec3 N, Material m) {
    vec3 color = constant_terms(m, params.ambient.rgb);
    float dist = length(P);
    if (dot(N, N) == 0.0 || dist == 0.0) return color;  // no usable normal: ambient only
    vec3 V = -P / dist;
    for (uint i = 0u; i < params.counts.y; ++i) {
        color += light_contribution(lights[i], m, P, N, V);
    }
    return color;
}

void main() {
    if (gl_GlobalInvocationID.x >= params.counts.x) return;
    uint e = params.counts.z + gl_GlobalInvocationID.x;
#if METHOD == METHOD_GOURAUD
    vec3 P = vertex_position(e) - params.eye.xyz;
    vec3 N = vertex_normal(e);
    float len2 = dot(N, N);
    N = len2 > 0.0 ? N * inversesqrt(len2) : vec3(0.0);
    uint material = vertex_material(e);
#if MATERIAL_INPUTS == MATERIAL_INPUTS_ON
    vec3 tint = surface[e].color.rgb;
#endif
#else
    uint i0 = indices[3u * e] - params.counts.w, i1 = indices[3u * e + 1u] - params.counts.w, i2 = indices[3u * e + 2u] - params.counts.w;
    vec3 a = vertex_position(i0) - params.eye.xyz;
    vec3 b = vertex_position(i1) - params.eye.xyz;
    vec3 c = vertex_position(i2) - params.eye.xyz;
    vec3 P = (a + b + c) / 3.0;
    vec3 face = cross(b - a, c - a);
    float len2 = dot(face, face);
    // A zero-area triangle has no face normal: ambient only.
    vec3 N = len2 > 0.0 ? face * inversesqrt(len2) : vec3(0.0);
    uint material = vertex_material(i0);
#if MATERIAL_INPUTS == MATERIAL_INPUTS_ON
    vec3 tint = (surface[i0].color.rgb + surface[i1].color.rgb + surface[i2].color.rgb) / 3.0;
#endif
#endif
    Material m = materials[material];
#if MATERIAL_INPUTS == MATERIAL_INPUTS_ON
    m.kd.rgb *= tint;
    m.ka.rgb *= m.kd.w > 0.5 ? tint : vec3(1.0);
#endif
    colors[COLORS_PER_ELEMENT * e] = vec4(sanitize(shade(P, N, m)), 1.0);
    colors[COLORS_PER_ELEMENT * e + 1u] = m.ka.w > 0.5 ? vec4(sanitize(shade(P, -N, m)), 1.0) : vec4(0.0);
}
