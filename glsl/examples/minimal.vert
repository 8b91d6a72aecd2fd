#version 460
// examples/minimal_deferred.rs, G-buffer pass, vertex stage: the world-space vertex is made
// camera-relative (the eye at the origin, as lighting.glsl expects) and projected.

layout(location = 0) in vec3 in_position;
layout(location = 1) in vec3 in_normal;

layout(push_constant) uniform ViewParams {
    mat4 view_proj;   // projection × camera rotation; no translation (positions are camera-relative)
    vec4 eye;         // xyz: the world-space camera position
} view;

layout(location = 0) out vec3 v_position;
layout(location = 1) out vec3 v_normal;

void main() {
    v_position = in_position - view.eye.xyz;
    v_normal = in_normal;
    gl_Position = view.view_proj * vec4(v_position, 1.0);
}
