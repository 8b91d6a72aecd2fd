#version 460
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_control_flow_attributes : require
// Lighting pass (Phong interpolation): one invocation per pixel reads the G-buffer and sums the
// lights with the shared equation in lighting.glsl. With CULLING, each 16×16 tile's point and spot
// lights have been listed (by the tile culling pass, tile_culling.comp, or in shared memory by this
// workgroup); every pixel of a tile loops over the directional lights and those lists only. With a few lights (UNROLLED_LIGHTS) the
// loop is unrolled when the pipeline is created, outside every branch (shade_unrolled), and reads
// the lights at constant offsets of a uniform buffer.

#include "lighting.glsl"
#include "gbuffer_encoding.glsl"

// CULLING_NONE: every light for every pixel. CULLING_TILE_PASS: the tile's lists from the tile
// culling pass (tile_culling.comp, the default). CULLING_IN_PASS: the lists built here, in shared
// memory (tile_lists_shared.glsl).
layout(constant_id = 4) const uint CULLING = CULLING_TILE_PASS;
// 0: the light count comes from the push constants and the loops read the lights at their index.
// 1 to UNROLLED_MAX_LIGHTS: exactly that many lights, the loop unrolled and reading `few_lights` at
// constant offsets, each light's kind known. Measured in docs/performance.md ("Few lights",
// "Brute-force lighting").
layout(constant_id = 5) const uint UNROLLED_LIGHTS = 0u;
// Of those, the first UNROLLED_DIRECTIONAL are directional, the next UNROLLED_POINT point lights,
// the next UNROLLED_SMOOTH_SPOT spot lights with the smooth falloff, the rest spot lights with the
// exponent falloff (the host orders the buffer so): each unrolled light runs only its kind's code.
layout(constant_id = 8) const uint UNROLLED_DIRECTIONAL = 0u;
layout(constant_id = 9) const uint UNROLLED_POINT = 0u;
layout(constant_id = 10) const uint UNROLLED_SMOOTH_SPOT = 0u;

// The workgroup is a 16×16 tile with culling (TILE), so that every subgroup lies in one tile and
// the tile's list entries are subgroup-uniform; else a strip of 4 rows, 256 or 64 pixels wide
// (specialisation constants 6 and 7, set by the host, LightLoop::workgroup): wide rows stream
// through the images better than tiles (~20 % less time than 16×16 at 1 light, 1920×1080), and
// llvmpipe pays a fixed cost per workgroup, so 256 wide beats 64 where the rectangle allows. On a
// device of fewer than 256 invocations per workgroup, narrower strips and tiles of several
// workgroups of fewer rows (each still inside one tile).
layout(local_size_x_id = 6, local_size_y_id = 7, local_size_z = 1) in;

// Storage images declare their formats: lavapipe has no shaderStorageImageReadWithoutFormat.
layout(set = 0, binding = 0, POSITION_FORMAT) uniform readonly image2D g_position;
layout(set = 0, binding = 1, NORMAL_FORMAT) uniform readonly image2D g_normal;
layout(set = 0, binding = 2, r32ui) uniform readonly uimage2D g_material;
layout(set = 0, binding = 3, rgba32f) uniform writeonly image2D out_color;
layout(std430, set = 0, binding = 4) readonly buffer Lights { Light lights[]; };
layout(std430, set = 0, binding = 5) readonly buffer Materials { Material materials[]; };
// With MATERIALS_UNIFORM (scenes of at most UNIFORM_MATERIALS materials), the first
// UNIFORM_MATERIALS of binding 5 again, as a uniform buffer (the host pads the buffer to that many;
// 16 KiB, the most every Vulkan device allows). Why: lavapipe (Mesa 22.3's gallivm) loads a
// storage-buffer element at a per-pixel index lane by lane, each word behind a branch on the lane's
// mask and one on the buffer's bounds; a uniform-buffer element at a per-pixel index is a
// branch-free gather per word. Measured in docs/performance.md ("Materials from a uniform buffer").
layout(constant_id = 15) const bool MATERIALS_UNIFORM = false;
layout(std140, set = 0, binding = 8) uniform FewMaterials { Material few_materials[UNIFORM_MATERIALS]; };
// The first UNIFORM_LIGHTS lights of binding 4 again, as a uniform buffer (the host pads the buffer
// to that many; 16 320 bytes, under the 16 KiB every Vulkan device allows): the unrolled loop's
// lights, and with LIGHTS_UNIFORM (scenes of at most UNIFORM_LIGHTS lights) every loop's. Why:
// gallivm loads a storage-buffer element at an index it cannot prove uniform (a loop counter, a
// tile list's entry) with a loop over the 8 lanes, a branch on each lane's mask and one on the
// buffer's bounds for every word; a uniform-buffer element is a branch-free gather per word.
// Measured in docs/performance.md ("Lights from a uniform buffer").
layout(constant_id = 16) const bool LIGHTS_UNIFORM = false;
layout(std140, set = 0, binding = 6) uniform FewLights { Light few_lights[UNIFORM_LIGHTS]; };

// The tile culling pass's lists (lighting_params.glsl has their layout).
layout(std430, set = 0, binding = 7) readonly buffer TileLists { uint tile_words[]; };

#if MATERIAL_INPUTS == MATERIAL_INPUTS_ON
#extension GL_EXT_samplerless_texture_functions : require
// The G-buffer's material inputs (material_inputs.glsl): what multiplies kd (and ka when ka
// follows kd), and what multiplies ke, at each pixel. Sampled images read with texelFetch (exact,
// as imageLoad is): the four images above take the 4 storage images per stage Vulkan guarantees.
layout(set = 0, binding = 9) uniform texture2D g_tint;
layout(set = 0, binding = 10) uniform texture2D g_glow;
#endif

#include "lighting_params.glsl"
#include "light_culling.glsl"
#include "tile_lists_shared.glsl"

// Word `i` of the tile lists, for an `i` that is the same in every invocation of the subgroup
// (broadcast, as in light_at).
uint tile_word(uint i) {
#if SUBGROUPS == SUBGROUPS_USED
    return tile_words[subgroupBroadcastFirst(i)];
#else
    return tile_words[i];
#endif
}

// Light `i` of the buffer for the loops. From the uniform buffer the index is not broadcast
// (light_at): the gather costs the same whether or not LLVM can see that the lanes agree, and
// finding the first active lane is a loop over the lanes.
Light loop_light(uint i) {
    if (LIGHTS_UNIFORM) return few_lights[i];
    return light_at(i);
}

Material material_at(uint i) {
    if (MATERIALS_UNIFORM) return few_materials[i];
    return materials[i];
}

// Material `i` as pixel `q` sees it: with material inputs, its factors times the pixel's tint and glow.
Material pixel_material(uint i, ivec2 q) {
    Material m = material_at(i);
#if MATERIAL_INPUTS == MATERIAL_INPUTS_ON
    vec3 tint = texelFetch(g_tint, q, 0).rgb;
    m.kd.rgb *= tint;
    m.ka.rgb *= m.kd.w > 0.5 ? tint : vec3(1.0);
    m.ke.rgb *= texelFetch(g_glow, q, 0).rgb;
#endif
    return m;
}

// The unrolled loop, straight-line: no branch encloses the lights' loads, so that gallivm reads
// each word once for all lanes (a scalar load at a constant offset and a splat) instead of a
// gather per word, which it emits inside any branch or loop (`invocation_0_must_be_active` in
// Mesa 22.3's lp_bld_nir_soa.c). Every lane computes every term, with its G-buffer reads kept in
// the image; pixels without geometry or normal select their colour at the end. The values are
// those of the loop version (shade_loops). Measured in docs/performance.md ("Brute-force lighting",
// step 5).
void shade_unrolled() {
    ivec2 px = ivec2(global_id()) + rect_origin();
    ivec2 size = ivec2(params.size.xy);
    bool inside = px.x < size.x && px.y < size.y;
    ivec2 q = min(px, size - 1);
    uint texel = imageLoad(g_material, q).x;
    uint word = inside ? texel : NO_GEOMETRY;
    bool geometry = word != NO_GEOMETRY;
    vec3 P = decode_position(imageLoad(g_position, q), px);
    vec3 N = decode_normal(imageLoad(g_normal, q));
    Material m = pixel_material(geometry ? word & ~NO_NORMAL_BIT : 0u, q);
    vec3 ambient = constant_terms(m, params.ambient.rgb);
    float dist = length(P);
    vec3 V = -P / dist;
    vec3 lit = ambient;
    [[unroll]] for (uint i = 0u; i < UNROLLED_LIGHTS; ++i) {
        const uint first_spot = UNROLLED_DIRECTIONAL + UNROLLED_POINT;
        uint kind = i < UNROLLED_DIRECTIONAL ? LIGHT_DIRECTIONAL : i < first_spot ? LIGHT_POINT : LIGHT_SPOT;
        uint falloff = i < first_spot + UNROLLED_SMOOTH_SPOT ? FALLOFF_SMOOTH : FALLOFF_EXPONENT;
        lit += light_contribution_of_kind(few_lights[i], kind, falloff, m, P, N, V);
    }
    bool lights = (word & NO_NORMAL_BIT) == 0u && dist > 0.0;
    vec3 color = geometry ? (lights ? lit : ambient) : params.background.rgb;
    if (inside) imageStore(out_color, px, vec4(sanitize(color), 1.0));
}

// Every other loop: over the lights of each kind, or over a tile's lists.
void shade_loops() {
    // The dispatch covers only the rectangle the deferred meshes can reach (src/renderer/screen_rect.rs).
    ivec2 px = ivec2(global_id()) + rect_origin();
    bool inside = px.x < int(params.size.x) && px.y < int(params.size.y);
    uint word = inside ? imageLoad(g_material, px).x : NO_GEOMETRY;
    bool geometry = word != NO_GEOMETRY;
    vec3 P = geometry ? decode_position(imageLoad(g_position, px), px) : vec3(0.0);

    uint first_local = params.counts.x;
    uint first_spot = first_local + params.counts.y;
    // This workgroup's tile and its lists' counts (tiles numbered row by row over the rectangle).
    // From the invocation's pixel, not its workgroup: a workgroup may be part of a tile
    // (LightLoop::workgroup), never more.
    uvec2 tile = global_id() / uint(TILE);
    uint base = CULLING == CULLING_TILE_PASS ? tile_list_base(tile.x + tile.y * params.size.z) : 0u;
    uint tile_points = 0u, tile_spots = 0u, capacity = 0u;
    if (CULLING == CULLING_TILE_PASS) {
        tile_points = tile_word(base);
        tile_spots = tile_word(base + 1u);
        capacity = params.counts.w;
    } else if (CULLING == CULLING_IN_PASS) {
        build_shared_tile_lists(geometry, P, px, first_local, first_spot);
        tile_points = shared_points;
        tile_spots = shared_spots;
        capacity = SHARED_TILE_LIGHTS;
    }
    if (!inside) return;
    // One store site for background and lit pixels alike.
    vec3 color = params.background.rgb;
    if (geometry) {
        Material m = pixel_material(word & ~NO_NORMAL_BIT, px);
        color = constant_terms(m, params.ambient.rgb);
        float dist = length(P);
        if ((word & NO_NORMAL_BIT) == 0u && dist > 0.0) {
            vec3 N = decode_normal(imageLoad(g_normal, px));
            vec3 V = -P / dist;
            // One loop per kind, each compiling only its kind's code; a kind the scene lacks has
            // no loop. The point and spot loops run over the tile's lists, or over every light
            // of their kind without culling or when the tile's lists are full (slower, never wrong).
            // do-while, not for: lavapipe tests a loop's exit after the body, so a for loop runs
            // one more body with every lane masked off (a whole wasted light evaluation).
            bool every = CULLING == CULLING_NONE || tile_points + tile_spots > capacity;
            uint points = every ? params.counts.y : tile_points;
            uint spots = every ? light_count() - first_spot : tile_spots;
            if (SCENE_HAS_DIRECTIONAL) {
                uint i = 0u;
                if (first_local > 0u) do { color += light_contribution_of_kind(loop_light(i), LIGHT_DIRECTIONAL, 0u, m, P, N, V); } while (++i < first_local);
            }
            if (SCENE_HAS_POINT) {
                uint k = 0u;
                if (points > 0u) do {
                    uint i = every ? first_local + k : CULLING == CULLING_IN_PASS ? shared_lights[k] : tile_word(base + TILE_LIST_HEADER_WORDS + k);
                    color += light_contribution_of_kind(loop_light(i), LIGHT_POINT, 0u, m, P, N, V);
                } while (++k < points);
            }
            if (SCENE_HAS_SPOT) {
                uint k = 0u;
                if (spots > 0u) do {
                    uint i = every ? first_spot + k : CULLING == CULLING_IN_PASS ? shared_lights[capacity - 1u - k] : tile_word(base + TILE_LIST_HEADER_WORDS + capacity - 1u - k);
                    Light light = loop_light(i);
                    color += light_contribution_of_kind(light, LIGHT_SPOT, light.kind.z, m, P, N, V);
                } while (++k < spots);
            }
        }
    }
    imageStore(out_color, px, vec4(sanitize(color), 1.0));
}

void main() {
    if (UNROLLED_LIGHTS > 0u) {
        shade_unrolled();
    } else {
        shade_loops();
    }
}
