#version 460
#extension GL_GOOGLE_include_directive : require
// examples/minimal_deferred.rs, lighting pass: one invocation per pixel reads the G-buffer and
// evaluates illume's lighting equation over every light.

// Includes resolve from glsl/ (build.rs), so this is the engine's own equation, not a copy.
#include "lighting.glsl"

layout(local_size_x = 8, local_size_y = 8, local_size_z = 1) in;

layout(set = 0, binding = 0, rgba32f) uniform readonly image2D g_position;
layout(set = 0, binding = 1, rgba32f) uniform readonly image2D g_normal;
layout(set = 0, binding = 2, rgba32f) uniform writeonly image2D out_color;
layout(std430, set = 0, binding = 3) readonly buffer Lights { Light lights[]; };

layout(push_constant) uniform ShadingParams {
    Material material;  // the mesh's one material
    vec4 ambient;       // rgb: the ambient intensity Ia
    vec4 background;    // rgb: the colour where no surface was drawn
} shading;

void main() {
    ivec2 px = ivec2(gl_GlobalInvocationID.xy);
    // The last workgroups of a row or column reach past the image.
    if (any(greaterThanEqual(px, imageSize(out_color)))) return;
    vec4 position = imageLoad(g_position, px);
    vec3 color = shading.background.rgb;
    if (position.w > 0.0) {
        vec3 P = position.xyz;
        vec3 N = imageLoad(g_normal, px).xyz;
        vec3 V = normalize(-P);
        color = constant_terms(shading.material, shading.ambient.rgb);
        for (int i = 0; i < lights.length(); ++i) {
            color += light_contribution(lights[i], shading.material, P, N, V);
        }
    }
    imageStore(out_color, px, vec4(sanitize(color), 1.0));
}
