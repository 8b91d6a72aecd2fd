#version 460
#extension GL_GOOGLE_include_directive : require
// G-buffer pass, fragment stage: store what the lighting pass needs and nothing else — the
// camera-relative position, the renormalised interpolated normal, and the material index.

#include "lighting.glsl"
#include "gbuffer_encoding.glsl"

layout(location = 0) in vec3 v_position;
layout(location = 1) in vec3 v_normal;
layout(location = 2) flat in uint v_material;
#if MESH_IDS == MESH_IDS_ON
layout(location = 3) flat in uint v_mesh;
#endif

layout(std430, set = 0, binding = 0) readonly buffer Materials { Material materials[]; };

layout(push_constant) uniform Frame {
    mat4 view_proj;
    vec4 eye;
    vec4 forward;     // the camera's unit viewing direction
} frame;

layout(location = 0) out vec4 out_position;
layout(location = 1) out vec4 out_normal;
layout(location = 2) out uint out_material;
#if MESH_IDS == MESH_IDS_ON
// The mesh AOV's attachment (cleared to NO_GEOMETRY like the material word).
layout(location = 3) out uint out_mesh;
#endif

void main() {
    // Interpolation shortens normals between differing vertex normals: renormalise (Phong 1975).
    float len2 = dot(v_normal, v_normal);
    vec3 n = len2 > 0.0 ? v_normal * inversesqrt(len2) : vec3(0.0);
    bool two_sided = materials[v_material].ka.w > 0.5;
    if (!gl_FrontFacing) {
        // glTF: single-sided materials are back-face culled; two-sided ones are lit from behind.
        if (!two_sided) discard;
        n = -n;
    }
    out_position = encode_position(v_position, frame.forward.xyz);
    out_normal = encode_normal(n);
    // NO_NORMAL_BIT: no usable normal (zero-length or missing), so the lighting pass gives the surface
    // the ambient term only. The clear value NO_GEOMETRY marks pixels without geometry.
    out_material = v_material | (len2 > 0.0 ? 0u : NO_NORMAL_BIT);
#if MESH_IDS == MESH_IDS_ON
    out_mesh = v_mesh;
#endif
}
