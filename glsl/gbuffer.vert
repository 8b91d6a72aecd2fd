#version 460
#extension GL_GOOGLE_include_directive : require
// G-buffer pass, vertex stage: world-space vertices (already flattened by the loader) are made
// camera-relative here, so every later stage works near the origin where f32 is most precise.
// Compiled with MESH_IDS (MESH_IDS_OFF or MESH_IDS_ON): whether the draw's first instance, the mesh
// primitive instance's index, goes on to the fragment stage; and with MATERIAL_INPUTS: whether the
// surface vertex inputs (texture coordinates, COLOR_0, tangent; a second vertex buffer) and the
// material's texture slots do (material_inputs.glsl).

#include "interface.glsl"

layout(location = 0) in vec3 in_position;
layout(location = 1) in vec3 in_normal;
layout(location = 2) in uint in_material;
#if MATERIAL_INPUTS == MATERIAL_INPUTS_ON
layout(location = 3) in vec2 in_uv0;
layout(location = 4) in vec2 in_uv1;
layout(location = 5) in vec4 in_color;
layout(location = 6) in vec4 in_tangent;
#endif

layout(push_constant) uniform Frame {
    mat4 view_proj;   // projection × camera rotation (no translation: positions are camera-relative)
    vec4 eye;         // world-space camera position
    vec4 forward;     // the camera's unit viewing direction (for depth-only position encoding)
} frame;

layout(location = 0) out vec3 v_position;
layout(location = 1) out vec3 v_normal;
layout(location = 2) flat out uint v_material;
#if MATERIAL_INPUTS == MATERIAL_INPUTS_ON
#define VARYING out
#define MATERIAL_INPUTS_BINDING 1
#include "material_inputs.glsl"
#endif
#if MESH_IDS == MESH_IDS_ON
layout(location = 7) flat out uint v_mesh;
#endif

void main() {
    vec3 p = in_position - frame.eye.xyz;
    v_position = p;
    v_normal = in_normal;
    v_material = in_material;
#if MATERIAL_INPUTS == MATERIAL_INPUTS_ON
    // The tangent in world space, like the normal (the camera-relative shift does not rotate).
    pass_material_inputs(in_material, in_uv0, in_uv1, in_color, in_tangent);
#endif
#if MESH_IDS == MESH_IDS_ON
    // One instance per draw, starting at the mesh's index (GBufferPass::record).
    v_mesh = uint(gl_InstanceIndex);
#endif
    // precise (no contraction into fused multiply-adds, no reassociation): the G-buffer in two
    // draws (a device with too few colour attachments for one) draws the same meshes with two
    // variants of this shader, and its second draw keeps the fragments whose depth EQUALS the
    // first's, so both must compute every position bit for bit alike. (Not `invariant
    // gl_Position`: glslang puts that on a member of gl_PerVertex, where Mesa refuses it.)
    precise vec4 clip = frame.view_proj * vec4(p, 1.0);
    gl_Position = clip;
}
