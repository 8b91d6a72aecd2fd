#version 460
#extension GL_GOOGLE_include_directive : require
#extension GL_KHR_shader_subgroup_arithmetic : require
#extension GL_KHR_shader_subgroup_ballot : require
#extension GL_EXT_control_flow_attributes : require
// Lighting pass (Phong interpolation): one invocation per pixel reads the G-buffer and sums the
// lights with the shared equation in lighting.glsl. With CULLING on, each 16×16 tile first builds
// the lists of point and spot lights that can reach its pixels in shared memory (tiled deferred
// shading), then every pixel of the tile loops over the directional lights and those lists only. With a few lights (UNROLLED_LIGHTS) the loop is
// unrolled when the pipeline is created and reads the lights at constant offsets of a uniform buffer.

#include "lighting.glsl"
#include "gbuffer_encoding.glsl"

layout(constant_id = 4) const bool CULLING = true;
// 0: the light count comes from the push constants and the loop reads the storage buffer. 1 to
// UNROLLED_MAX_LIGHTS: exactly that many lights, the loop unrolled and reading `few_lights`. Why: a
// loop counter is not a compile-time uniform, so lavapipe (Mesa 22.3's gallivm) loads each light's 24
// words lane by lane, 8 times per SIMD batch; a load at a constant uniform-buffer offset is one scalar
// load broadcast to all lanes. Measured in docs/performance.md ("Few lights").
layout(constant_id = 5) const uint UNROLLED_LIGHTS = 0u;
// Of those, the first UNROLLED_DIRECTIONAL are directional, the next UNROLLED_POINT point lights,
// the next UNROLLED_SMOOTH_SPOT spot lights with the smooth falloff, the rest spot lights with the
// exponent falloff (the host orders the buffer so): each unrolled light runs only its kind's code.
layout(constant_id = 8) const uint UNROLLED_DIRECTIONAL = 0u;
layout(constant_id = 9) const uint UNROLLED_POINT = 0u;
layout(constant_id = 10) const uint UNROLLED_SMOOTH_SPOT = 0u;
#define UNROLLED_MAX_LIGHTS 8

// The workgroup is a 16×16 tile with culling (TILE), else a strip of 64×4 pixels (specialisation
// constants 6 and 7, set by the host): without tiles to share, wide rows stream through the images
// better (measured on lavapipe: ~20 % less time than 16×16 at 1 light, 1920×1080).
#define TILE 16
layout(local_size_x_id = 6, local_size_y_id = 7, local_size_z = 1) in;

// Storage images declare their formats: lavapipe has no shaderStorageImageReadWithoutFormat.
layout(set = 0, binding = 0, POSITION_FORMAT) uniform readonly image2D g_position;
layout(set = 0, binding = 1, NORMAL_FORMAT) uniform readonly image2D g_normal;
layout(set = 0, binding = 2, r32ui) uniform readonly uimage2D g_material;
layout(set = 0, binding = 3, rgba32f) uniform writeonly image2D out_color;
layout(std430, set = 0, binding = 4) readonly buffer Lights { Light lights[]; };
layout(std430, set = 0, binding = 5) readonly buffer Materials { Material materials[]; };
// The first UNROLLED_MAX_LIGHTS lights of binding 4 again (the host pads the buffer to that many).
layout(std140, set = 0, binding = 6) uniform FewLights { Light few_lights[UNROLLED_MAX_LIGHTS]; };

// Light `i` of the buffer, for an `i` that is the same in every invocation (a loop counter, an entry
// of the tile's list). Why the broadcast: lavapipe (Mesa 22.3's gallivm) loads a buffer element whose
// index it cannot prove uniform lane by lane (24 words × 8 lanes per light); the first lane's index,
// broadcast, lets LLVM fold those into one load per word. Measured in docs/performance.md.
Light light_at(uint i) {
    return lights[subgroupBroadcastFirst(i)];
}

layout(push_constant) uniform Params {
    vec4 ambient;      // rgb: I_a
    vec4 background;   // rgb: colour of pixels with no geometry
    uvec4 size;        // x, y: image size; z: light count; w: origin of the dispatched rectangle, x | y << 16
    uvec4 kinds;       // directional, point, smooth-spot, exponent-spot light counts (the buffer's order)
    // For POSITION_ENCODING 2 (depth only): the camera's axes (camera-to-world rotation columns)
    // and its projection: x, y = tan(half fov) × aspect, tan(half fov) — or xmag, ymag when z = 1
    // (orthographic).
    vec4 right;
    vec4 up;
    vec4 back;
    vec4 projection;
} params;

// The camera-relative position of pixel `px` from the G-buffer.
vec3 load_position(ivec2 px) {
    vec4 e = imageLoad(g_position, px);
#if POSITION_ENCODING == 2
    // The pixel centre's ray, as camera.rs defines it (View::pixel_ray), at view depth e.x.
    vec2 ndc = (vec2(px) + 0.5) / vec2(params.size.xy) * 2.0 - 1.0;
    float z = e.x;
    vec2 xy = params.projection.z > 0.5 ? ndc * params.projection.xy : ndc * params.projection.xy * z;
    return mat3(params.right.xyz, params.up.xyz, params.back.xyz) * vec3(xy.x, -xy.y, -z);
#else
    return e.xyz;
#endif
}

const uint NO_GEOMETRY = 0xFFFFFFFFu;
const uint NO_NORMAL_BIT = 0x80000000u;

#include "light_culling.glsl"

// A float's bits as a uint whose unsigned order is the float order (negative floats flipped), so
// atomicMin/atomicMax on uints give float min/max.
uint ordered(float f) {
    uint u = floatBitsToUint(f);
    return (u & 0x80000000u) != 0u ? ~u : u | 0x80000000u;
}
float unordered(uint u) {
    return uintBitsToFloat((u & 0x80000000u) != 0u ? u & 0x7FFFFFFFu : ~u);
}

// The tile's lists share one array: point lights from its start, spot lights from its end, so
// that each list can be looped over with only its kind's code (a loop over a mixed list would run
// point and spot code for every light). Directional lights reach every tile and need no list.
#define MAX_TILE_LIGHTS 1024
shared uint tile_lo[3];
shared uint tile_hi[3];
shared uint tile_points;
shared uint tile_spots;
shared uint tile_lights[MAX_TILE_LIGHTS];
uint tile_spot(uint k) { return tile_lights[MAX_TILE_LIGHTS - 1u - k]; }

void main() {
    // The dispatch covers only the rectangle the deferred meshes can reach (src/renderer/screen_rect.rs).
    ivec2 px = ivec2(gl_GlobalInvocationID.xy + uvec2(params.size.w & 0xFFFFu, params.size.w >> 16));
    bool inside = px.x < int(params.size.x) && px.y < int(params.size.y);
    uint word = inside ? imageLoad(g_material, px).x : NO_GEOMETRY;
    bool geometry = word != NO_GEOMETRY;
    vec3 P = geometry ? load_position(px) : vec3(0.0);

    uint first_local = params.kinds.x;
    uint first_spot = first_local + params.kinds.y;
    if (CULLING) {
        // 1. The tile's bounds: min/max of its pixels' positions (pixels without geometry don't count).
        if (gl_LocalInvocationIndex == 0u) {
            for (int i = 0; i < 3; ++i) { tile_lo[i] = 0xFFFFFFFFu; tile_hi[i] = 0u; }
            tile_points = 0u;
            tile_spots = 0u;
        }
        barrier();
        // Reduce within the subgroup first, then one shared atomic per subgroup (not per pixel).
        for (int i = 0; i < 3; ++i) {
            uint lo = subgroupMin(geometry ? ordered(P[i]) : 0xFFFFFFFFu);
            uint hi = subgroupMax(geometry ? ordered(P[i]) : 0u);
            if (subgroupElect()) { atomicMin(tile_lo[i], lo); atomicMax(tile_hi[i], hi); }
        }
        barrier();
        // 2. Each invocation tests every 256th point or spot light against the bounds and appends
        // the survivors to its kind's list (the host orders the buffer: directional, point, spot).
        bool any_geometry = tile_hi[0] != 0u;
        if (any_geometry) {
            vec3 lo = vec3(unordered(tile_lo[0]), unordered(tile_lo[1]), unordered(tile_lo[2]));
            vec3 hi = vec3(unordered(tile_hi[0]), unordered(tile_hi[1]), unordered(tile_hi[2]));
            uint i = first_local + gl_LocalInvocationIndex;
            if (i < params.size.z) do {
                bool spot = SCENE_HAS_SPOT && i >= first_spot;
                if (local_light_reaches_box(lights[i], spot, lo, hi)) {
                    // A full array (both lists together over MAX_TILE_LIGHTS) is detected below;
                    // the slots written then may collide, but are not read.
                    uint slot;
                    if (spot) slot = atomicAdd(tile_spots, 1u); else slot = atomicAdd(tile_points, 1u);
                    if (slot < MAX_TILE_LIGHTS) tile_lights[spot ? MAX_TILE_LIGHTS - 1u - slot : slot] = i;
                }
            } while ((i += TILE * TILE) < params.size.z);
        }
        barrier();
    }
    if (!inside) return;
    // One store site for background and lit pixels alike.
    vec3 color = params.background.rgb;
    if (geometry) {
        Material m = materials[word & ~NO_NORMAL_BIT];
        color = ambient_term(m, params.ambient.rgb);
        float dist = length(P);
        if ((word & NO_NORMAL_BIT) == 0u && dist > 0.0) {
            vec3 N = decode_normal(imageLoad(g_normal, px));
            vec3 V = -P / dist;
            if (UNROLLED_LIGHTS > 0u) {
                [[unroll]] for (uint i = 0u; i < UNROLLED_LIGHTS; ++i) {
                    const uint first_spot = UNROLLED_DIRECTIONAL + UNROLLED_POINT;
                    uint kind = i < UNROLLED_DIRECTIONAL ? LIGHT_DIRECTIONAL : i < first_spot ? LIGHT_POINT : LIGHT_SPOT;
                    uint falloff = i < first_spot + UNROLLED_SMOOTH_SPOT ? FALLOFF_SMOOTH : FALLOFF_EXPONENT;
                    color += light_contribution_of_kind(few_lights[i], kind, falloff, m, P, N, V);
                }
            } else {
                // One loop per kind, each compiling only its kind's code; a kind the scene lacks has
                // no loop. The point and spot loops run over the tile's lists, or over every light
                // of their kind without culling or when the tile's array is full (slower, never wrong).
                // do-while, not for: lavapipe tests a loop's exit after the body, so a for loop runs
                // one more body with every lane masked off (a whole wasted light evaluation).
                bool every = !CULLING || tile_points + tile_spots > MAX_TILE_LIGHTS;
                uint points = every ? params.kinds.y : tile_points;
                uint spots = every ? params.size.z - first_spot : tile_spots;
                if (SCENE_HAS_DIRECTIONAL) {
                    uint i = 0u;
                    if (first_local > 0u) do { color += light_contribution_of_kind(light_at(i), LIGHT_DIRECTIONAL, 0u, m, P, N, V); } while (++i < first_local);
                }
                if (SCENE_HAS_POINT) {
                    uint k = 0u;
                    if (points > 0u) do {
                        uint i = every ? first_local + k : tile_lights[k];
                        color += light_contribution_of_kind(light_at(i), LIGHT_POINT, 0u, m, P, N, V);
                    } while (++k < points);
                }
                if (SCENE_HAS_SPOT) {
                    uint k = 0u;
                    if (spots > 0u) do {
                        Light light = light_at(every ? first_spot + k : tile_spot(k));
                        color += light_contribution_of_kind(light, LIGHT_SPOT, light.kind.z, m, P, N, V);
                    } while (++k < spots);
                }
            }
        }
    }
    imageStore(out_color, px, vec4(sanitize(color), 1.0));
}
