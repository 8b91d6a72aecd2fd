#version 460
// examples/minimal_deferred.rs, G-buffer pass, fragment stage: stores what the lighting pass needs,
// the camera-relative position and the unit normal, both RGBA32F.

layout(location = 0) in vec3 v_position;
layout(location = 1) in vec3 v_normal;

layout(location = 0) out vec4 out_position;
layout(location = 1) out vec4 out_normal;

void main() {
    // w = 1 marks a surface: the attachment is cleared to 0, so background pixels have w = 0.
    out_position = vec4(v_position, 1.0);
    // Interpolation shortens normals between differing vertex normals: renormalise.
    out_normal = vec4(normalize(v_normal), 0.0);
}
