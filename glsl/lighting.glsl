// lighting.glsl — illume's one lighting equation. Every lighting shader (the per-pixel compute pass,
// the Gouraud vertex pass, the flat per-triangle pass) includes this file; none has its own copy.
// The Rust mirror in f64 is src/reference/lighting.rs and must stay term-for-term identical.
//
//   I = ke + ka·Ia + Σ_i att_i · spot_i · I_li · [ kd·(N·L_i) + ks·spec_i ]     (Phong 1975; OpenGL 1.x)
//
//   ke: the material's emission (glTF emissiveFactor × emissiveTexture × emissive strength), a
//   constant term like OpenGL's GL_EMISSION;
//
//   both bracket terms count only where N·L_i > 0 (the seed's conditions);
//   spec_i = (N·H_i)^n, H = normalize(L + V)                (Blinn-Phong, Blinn 1977; SPECULAR_MODEL 0)
//   spec_i = (V·R_i)^n, R = 2(L·N)N − L                    (Phong; SPECULAR_MODEL 1)
//   spec_i counts only where its base is > 0, so pow() never sees a negative or zero base, and only
//   where N·L > SPECULAR_HORIZON (1e-4); see the robustness guards below for NaN, Inf and overflow.
//   att_i: 1 / (kc + kl·d + kq·d²)                                  (polynomial, the seed's model)
//          max(min(1 − (d/range)⁴, 1), 0) / max(d², 1e-8)           (KHR_lights_punctual)
//   spot_i: 0 if cos θ < cos(outer), else cos θ ^ exponent           (the seed's / OpenGL's model)
//           a = clamp((cos θ − cos outer) / max(1e-3, cos inner − cos outer), 0, 1); a²   (KHR smooth)
//
// Positions are camera-relative (the eye is the origin), so V = normalize(−P).

#ifndef ILLUME_LIGHTING_GLSL
#define ILLUME_LIGHTING_GLSL

// LIGHT_*, ATTENUATION_*, FALLOFF_*, SPECULAR_*: the codes, defined in src/gpu/interface.rs.
#include "interface.glsl"

// std430, 96 bytes; mirrored by GpuLight in src/gpu/types.rs (checked member by member against this
// shader's reflection by tests/shader_interface.rs).
struct Light {
    vec4 position;   // xyz: camera-relative position (point, spot)
    vec4 direction;  // xyz: unit direction the light travels (spot, directional); w: range, 0 = none
    vec4 intensity;  // rgb: I_l = colour × intensity
    vec4 spot;       // x: cos(outer cone), y: cos(inner cone), z: spot exponent
    vec4 atten;      // xyz: kc, kl, kq; w: cull radius (0 = unbounded), see src/gpu/lights.rs
    uvec4 kind;      // x: LIGHT_*, y: ATTENUATION_*, z: FALLOFF_*
};

// std430, 64 bytes; mirrored by GpuMaterial in src/gpu/types.rs (checked likewise).
struct Material {
    vec4 ka;         // rgb: ka; w: 1 = two-sided
    vec4 kd;         // rgb: kd; w: 1 = ka follows kd (a base colour texture or COLOR_0 scales both)
    vec4 ks;         // rgb: ks; w: shininess n
    vec4 ke;         // rgb: ke, the emission
};

// SPECULAR_BLINN_PHONG (N·H)^n or SPECULAR_PHONG (V·R)^n. A specialisation constant: one pipeline per
// model, no per-pixel branch on a choice the frame has already made.
layout(constant_id = 0) const uint SPECULAR_MODEL = SPECULAR_BLINN_PHONG;

// What the scene contains, as specialisation constants: code for features a scene lacks is removed
// when the pipeline is compiled, so no pixel branches on them ("model no more than a scene needs").
layout(constant_id = 1) const bool SCENE_HAS_SPOT = true;
layout(constant_id = 2) const bool SCENE_HAS_POLYNOMIAL = true;   // any light with 1/(kc + kl·d + kq·d²)
layout(constant_id = 3) const bool SCENE_HAS_KHR = true;          // any light with the KHR window / d²
layout(constant_id = 17) const bool SCENE_HAS_RANGE = true;       // any KHR light with a range (its window)
// Which light kinds and spot falloffs occur. A shader's loop over lights of any kind runs, on a SIMD
// driver, every kind's code for every light, masked (lavapipe executes both sides of a branch): a
// kind the scene lacks is removed here, and when one kind or falloff is left no branch remains.
layout(constant_id = 11) const bool SCENE_HAS_DIRECTIONAL = true;
layout(constant_id = 12) const bool SCENE_HAS_POINT = true;
layout(constant_id = 13) const bool SCENE_HAS_SMOOTH_SPOT = true;
layout(constant_id = 14) const bool SCENE_HAS_EXPONENT_SPOT = true;
// Whether any material emits (ke ≠ 0 or an emissive texture): without, ke is never read.
layout(constant_id = 18) const bool SCENE_HAS_EMISSIVE = true;

// ---- Robustness guards. Each is measured by a case of the stability suite (crates/lab/src/stability/,
// docs/stability.md) and mirrored in src/reference/lighting.rs. NaN is tested on the bits, not with
// isnan() or x != x, which a compiler that assumes NaN-free float maths may fold away.

// The largest finite f32. The pixel's sum is clamped to it, so a sum that overflows (4225 lights of
// 1e37) saturates instead of becoming +Inf (stability: very many and bright lights), as does an infinite
// parameter (stability: NaN/Inf parameters).
const float COLOR_MAX = 3.40282347e38;

// The specular term, unlike the diffuse one, has no N·L factor: at the horizon it would jump from
// its full value to 0. It needs N·L > 1e-4 (0.006° above the horizon), so that the f32 rounding of
// an N·L that is 0 in exact arithmetic (a light in the surface plane: ±1e-7/d) cannot switch
// highlights on and off from pixel to pixel (stability: a light in the surface plane). The diffuse term, continuous there, keeps N·L > 0.
const float SPECULAR_HORIZON = 1e-4;

bool is_nan(float x) {
    return (floatBitsToUint(x) & 0x7FFFFFFFu) > 0x7F800000u;
}

// NaN → 0, then clamp to [0, COLOR_MAX] (+Inf → COLOR_MAX). Applied to every colour a shader writes
// (stability: very many and bright lights; NaN/Inf parameters).
vec3 sanitize(vec3 c) {
    bvec3 nan = greaterThan(floatBitsToUint(c) & uvec3(0x7FFFFFFFu), uvec3(0x7F800000u));
    return mix(clamp(c, vec3(0.0), vec3(COLOR_MAX)), vec3(0.0), nan);
}

// pow for the equation's cosines (N·H, V·R, the spot's cos θ; callers pass a base ≥ 0): the base is
// clamped to ≤ 1, since rounding can leave a cosine an ulp above 1 (1.0000001^1e6 = 1.1), and a base
// of 1 gives 1 for every exponent, since pow(1, +Inf) is exp2(Inf · 0) = NaN on GPUs (an exponent
// beyond f32, e.g. a spot exponent of 1e39, arrives as +Inf) (stability: shininess; spotlights).
float cos_pow(float c, float e) {
    float x = min(c, 1.0);
    return x >= 1.0 ? 1.0 : pow(x, e);
}

// Choices made by a light's own parameters are selects, not branches, here and in
// spot_attenuation: lavapipe re-specialises a shader on uniform-buffer values that alone decide a
// branch ("inlinable uniforms") each time the buffer is bound — every frame — and recompiles it.
float distance_attenuation(Light light, float d) {
    float polynomial = 1.0 / (light.atten.x + light.atten.y * d + light.atten.z * d * d);
    float r = d / light.direction.w;
    float window = SCENE_HAS_RANGE && light.direction.w > 0.0 ? clamp(1.0 - (r * r) * (r * r), 0.0, 1.0) : 1.0;
    float khr = window / max(d * d, 1e-8);
    if (!SCENE_HAS_KHR) return polynomial;
    if (!SCENE_HAS_POLYNOMIAL) return khr;
    return light.kind.y == ATTENUATION_POLYNOMIAL ? polynomial : khr;
}

// L: unit vector from the surface towards the light; `falloff` is light.kind.z.
float spot_attenuation(Light light, uint falloff, vec3 L) {
    float cos_angle = dot(light.direction.xyz, -L);
    float a;
    if (!SCENE_HAS_SMOOTH_SPOT || (SCENE_HAS_EXPONENT_SPOT && falloff == FALLOFF_EXPONENT)) {
        // Exponent 0 means "no falloff inside the cone"; avoids pow(0, 0) at a π/2 cone's rim.
        float inside = light.spot.z == 0.0 ? 1.0 : cos_pow(max(cos_angle, 0.0), light.spot.z);
        a = cos_angle < light.spot.x ? 0.0 : inside;
    } else {
        float scale = 1.0 / max(1e-3, light.spot.y - light.spot.x);
        float s = clamp((cos_angle - light.spot.x) * scale, 0.0, 1.0);
        a = s * s;
    }
    // A zero spot direction (rejected by validation) has no cone: the spot contributes nothing
    // (without this, a pi/2 cone with exponent 0 would light everything, as cos θ = 0 ≥ cos(pi/2)) (stability: spotlights).
    return dot(light.direction.xyz, light.direction.xyz) == 0.0 ? 0.0 : a;
}

float specular_base(vec3 N, vec3 L, vec3 V) {
    if (SPECULAR_MODEL == SPECULAR_PHONG) {
        vec3 R = 2.0 * dot(L, N) * N - L;
        return dot(V, R);
    }
    vec3 h = L + V;
    float hh = dot(h, h);
    // L = −V: the half vector is undefined; no highlight.
    return hh < 1e-12 ? 0.0 : dot(N, h * inversesqrt(hh));
}

// The bracket of one light, times its attenuation and intensity. P camera-relative, N and V unit.
// `kind` and `falloff` are light.kind.x and .z, passed separately so that a caller that knows them
// at compile time (the unrolled loop of lighting.comp) compiles only that kind's code.
// Straight-line: every term is computed and the conditions select, with the values and guards of
// the equation above (and of its early-return mirror in src/reference/lighting.rs). A SIMD driver
// (lavapipe) runs both sides of a branch under a lane mask anyway; selects spare it the masks.
vec3 light_contribution_of_kind(Light light, uint kind, uint falloff, Material m, vec3 P, vec3 N, vec3 V) {
    vec3 L;
    float att = 1.0;
    bool none = false;
    if (SCENE_HAS_DIRECTIONAL && kind == LIGHT_DIRECTIONAL) {
        L = -light.direction.xyz;
    } else {
        vec3 to_light = light.position.xyz - P;
        float d = length(to_light);
        // A light exactly at the shaded point has no direction: it contributes nothing.
        none = d == 0.0;
        L = to_light / d;
        att = distance_attenuation(light, d);
        if (SCENE_HAS_SPOT && kind == LIGHT_SPOT) att *= spot_attenuation(light, falloff, L);
    }
    float n_dot_l = dot(N, L);
    vec3 bracket = m.kd.rgb * n_dot_l;
    float base = specular_base(N, L, V);
    bool specular = n_dot_l > SPECULAR_HORIZON && base > 0.0 && any(greaterThan(m.ks.rgb, vec3(0.0)));
    bracket = specular ? bracket + m.ks.rgb * cos_pow(base, m.ks.w) : bracket;
    vec3 c = att * light.intensity.rgb * bracket;
    // A contribution that is NaN in any channel (a NaN or Inf·0 parameter that skipped validation)
    // is dropped: the light contributes nothing at this point, the other lights still do (stability: NaN/Inf parameters).
    none = none || n_dot_l <= 0.0 || att <= 0.0 || is_nan(c.r + c.g + c.b);
    return none ? vec3(0.0) : c;
}

vec3 light_contribution(Light light, Material m, vec3 P, vec3 N, vec3 V) {
    return light_contribution_of_kind(light, light.kind.x, light.kind.z, m, P, N, V);
}

// The equation's constant terms, ke + ka·Ia: what a surface shows without (or before) its lights.
vec3 constant_terms(Material m, vec3 ambient) {
    vec3 a = m.ka.rgb * ambient;
    if (SCENE_HAS_EMISSIVE) a += m.ke.rgb;
    // A NaN constant term is 0, so it cannot hide the lights (stability: NaN/Inf parameters).
    return is_nan(a.r + a.g + a.b) ? vec3(0.0) : a;
}

#endif
