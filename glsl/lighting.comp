#version 460
#extension GL_GOOGLE_include_directive : require
// Lighting pass (Phong interpolation): one invocation per pixel reads the G-buffer and sums every
// light with the shared equation in lighting.glsl.

#include "lighting.glsl"
#include "gbuffer_encoding.glsl"

layout(local_size_x = 8, local_size_y = 8, local_size_z = 1) in;

// Storage images declare their formats: lavapipe has no shaderStorageImageReadWithoutFormat.
layout(set = 0, binding = 0, POSITION_FORMAT) uniform readonly image2D g_position;
layout(set = 0, binding = 1, NORMAL_FORMAT) uniform readonly image2D g_normal;
layout(set = 0, binding = 2, r32ui) uniform readonly uimage2D g_material;
layout(set = 0, binding = 3, rgba32f) uniform writeonly image2D out_color;
layout(std430, set = 0, binding = 4) readonly buffer Lights { Light lights[]; };
layout(std430, set = 0, binding = 5) readonly buffer Materials { Material materials[]; };

layout(push_constant) uniform Params {
    vec4 ambient;      // rgb: I_a
    vec4 background;   // rgb: colour of pixels with no geometry
    uvec4 size;        // x, y: image size; z: light count
} params;

const uint NO_GEOMETRY = 0xFFFFFFFFu;
const uint NO_NORMAL_BIT = 0x80000000u;

void main() {
    ivec2 px = ivec2(gl_GlobalInvocationID.xy);
    if (px.x >= int(params.size.x) || px.y >= int(params.size.y)) return;

    uint word = imageLoad(g_material, px).x;
    if (word == NO_GEOMETRY) {
        imageStore(out_color, px, vec4(params.background.rgb, 1.0));
        return;
    }
    Material m = materials[word & ~NO_NORMAL_BIT];
    vec3 color = ambient_term(m, params.ambient.rgb);
    vec3 P = imageLoad(g_position, px).xyz;
    float dist = length(P);
    if ((word & NO_NORMAL_BIT) == 0u && dist > 0.0) {
        vec3 N = decode_normal(imageLoad(g_normal, px));
        vec3 V = -P / dist;
        for (uint i = 0u; i < params.size.z; ++i) {
            color += light_contribution(lights[i], m, P, N, V);
        }
    }
    imageStore(out_color, px, vec4(color, 1.0));
}
