// gbuffer_encoding.glsl — how the G-buffer stores positions and normals. build.rs compiles the G-buffer
// and lighting shaders once per layout, defining POSITION_ENCODING and NORMAL_ENCODING; the Rust side
// (src/gbuffer_layout.rs) picks the matching image formats and SPIR-V.
//
//   POSITION_ENCODING POSITION_F32: camera-relative xyz in RGBA32F
//                     POSITION_F16: camera-relative xyz in RGBA16F
//                     POSITION_DEPTH: view depth (along the camera's forward axis) in R32F; the
//                        lighting pass rebuilds the position from the pixel's ray (4 bytes, not 16)
//   NORMAL_ENCODING   NORMAL_F16: xyz in RGBA16F   NORMAL_F32: xyz in RGBA32F
//                     NORMAL_OCT16: octahedral in RG16_SNORM
//   (the codes are defined in src/gpu/interface.rs)
//                     (octahedral map: Cigolle et al., JCGT 2014, "A Survey of Efficient
//                      Representations for Independent Unit Vectors", §3.1)

#ifndef ILLUME_GBUFFER_ENCODING_GLSL
#define ILLUME_GBUFFER_ENCODING_GLSL

#include "interface.glsl"

#if POSITION_ENCODING == POSITION_F32
#define POSITION_FORMAT rgba32f
#elif POSITION_ENCODING == POSITION_F16
#define POSITION_FORMAT rgba16f
#elif POSITION_ENCODING == POSITION_DEPTH
#define POSITION_FORMAT r32f
#endif

// `p` camera-relative; `forward` the camera's unit viewing direction.
vec4 encode_position(vec3 p, vec3 forward) {
#if POSITION_ENCODING == POSITION_DEPTH
    return vec4(dot(p, forward), 0.0, 0.0, 0.0);
#else
    return vec4(p, 1.0);
#endif
}

#if NORMAL_ENCODING == NORMAL_F16
#define NORMAL_FORMAT rgba16f
#elif NORMAL_ENCODING == NORMAL_F32
#define NORMAL_FORMAT rgba32f
#elif NORMAL_ENCODING == NORMAL_OCT16
#define NORMAL_FORMAT rg16_snorm
#endif

vec2 sign_not_zero(vec2 v) {
    return vec2(v.x >= 0.0 ? 1.0 : -1.0, v.y >= 0.0 ? 1.0 : -1.0);
}

// A zero normal ("no usable normal") must survive the round trip as zero: the .w / magnitude marks it.
vec4 encode_normal(vec3 n) {
#if NORMAL_ENCODING == NORMAL_OCT16
    if (dot(n, n) == 0.0) return vec4(0.0);
    vec2 p = n.xy / (abs(n.x) + abs(n.y) + abs(n.z));
    if (n.z < 0.0) p = (1.0 - abs(p.yx)) * sign_not_zero(p);
    return vec4(p, 0.0, 0.0);
#else
    return vec4(n, 0.0);
#endif
}

vec3 decode_normal(vec4 e) {
#if NORMAL_ENCODING == NORMAL_OCT16
    // A zero normal is told apart by the material word's NO_NORMAL_BIT, not here: (0, 0) is +Z.
    vec3 n = vec3(e.xy, 1.0 - abs(e.x) - abs(e.y));
    if (n.z < 0.0) n.xy = (1.0 - abs(n.yx)) * sign_not_zero(n.xy);
    return normalize(n);
#else
    float len2 = dot(e.xyz, e.xyz);
    return len2 > 0.0 ? e.xyz * inversesqrt(len2) : vec3(0.0);
#endif
}

#endif
