#version 460
#extension GL_GOOGLE_include_directive : require
// Tile culling pass (tiled deferred shading: Andersson, GDC 2011; Olsson & Assarsson 2011): one
// invocation per 16×16 tile of the lit rectangle. It bounds the tile's G-buffer positions, tests
// every point and spot light against the bounds (light_culling.glsl) and writes the survivors to
// the tile's list, which the lighting pass (lighting.comp) then loops over at every pixel.
//
// Why one invocation per tile, not one workgroup of 256 pixels per tile inside the lighting pass:
// lavapipe runs every instruction for every 8-wide SIMD batch, masked or not, so a workgroup that
// tests lights costs ≥ one light test per batch (32 per tile); here 8 tiles share a batch and each
// light is loaded once per batch (light_at). Measured in docs/performance.md.

#include "lighting.glsl"
#include "gbuffer_encoding.glsl"

layout(local_size_x = 64, local_size_y = 1, local_size_z = 1) in;

layout(set = 0, binding = 0, POSITION_FORMAT) uniform readonly image2D g_position;
layout(set = 0, binding = 1, r32ui) uniform readonly uimage2D g_material;
layout(std430, set = 0, binding = 2) readonly buffer Lights { Light lights[]; };
layout(std430, set = 0, binding = 3) writeonly buffer TileLists { uint tile_words[]; };

#include "lighting_params.glsl"
#include "light_culling.glsl"

void main() {
    // The rectangle's tiles, row by row; the buffer holds exactly their lists, and the dispatch is
    // rounded up to whole workgroups.
    uint tiles_x = params.size.z;
    uint tile = global_id().x;
    if (tile_list_base(tile + 1u) > uint(tile_words.length())) return;
    ivec2 corner = rect_origin() + ivec2(tile % tiles_x, tile / tiles_x) * TILE;

    // 1. The tile's bounds: the box of its pixels' camera-relative positions (pixels without
    // geometry don't count). It holds the tile's depth range inside its frustum, and is far tighter
    // than the frustum slab where a tile straddles a depth discontinuity.
    vec3 lo = vec3(3.0e38), hi = vec3(-3.0e38);
    bool any_geometry = false;
    for (int y = 0; y < TILE; ++y) {
        for (int x = 0; x < TILE; ++x) {
            ivec2 px = corner + ivec2(x, y);
            bool inside = px.x < int(params.size.x) && px.y < int(params.size.y);
            if (inside && imageLoad(g_material, px).x != NO_GEOMETRY) {
                vec3 P = decode_position(imageLoad(g_position, px), px);
                lo = min(lo, P);
                hi = max(hi, P);
                any_geometry = true;
            }
        }
    }

    // 2. Every point and spot light against the bounds (the host orders the buffer: directional,
    // point, spot; directional lights reach every tile and are not listed). The light index is the
    // same in every invocation, so each light is loaded once per batch.
    uint first_local = params.counts.x;
    uint first_spot = first_local + params.counts.y;
    uint capacity = params.counts.w;
    uint base = tile_list_base(tile);
    uint points = 0u, spots = 0u;
    uint i = first_local;
    if (any_geometry && i < light_count()) do {
        bool spot = SCENE_HAS_SPOT && i >= first_spot;
        if (local_light_reaches_box(light_at(i), spot, lo, hi)) {
            // Past the capacity the counts go on (the list is then "full"), the entries stop.
            if (spot) {
                if (spots < capacity) tile_words[base + TILE_LIST_HEADER_WORDS + capacity - 1u - spots] = i;
                ++spots;
            } else {
                if (points < capacity) tile_words[base + TILE_LIST_HEADER_WORDS + points] = i;
                ++points;
            }
        }
    } while (++i < light_count());
    tile_words[base] = points;
    tile_words[base + 1u] = spots;
}
