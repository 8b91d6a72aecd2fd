// tile_lists_shared.glsl — tiled culling inside the lighting pass (CULLING 2 in lighting.comp), the
// classic tiled deferred layout (Andersson, GDC 2011): the invocations of a 16×16 tile's
// workgroup reduce the tile's bounds and test the lights into a list in shared memory. The default
// (CULLING 1) is the separate tile culling pass, measured faster on lavapipe, where every one of the
// 32 SIMD batches of the workgroup runs the light tests, masked or not (docs/performance.md).
// Include after light_culling.glsl and lighting_params.glsl.

#ifndef ILLUME_TILE_LISTS_SHARED_GLSL
#define ILLUME_TILE_LISTS_SHARED_GLSL

#if SUBGROUPS == SUBGROUPS_USED
#extension GL_KHR_shader_subgroup_arithmetic : require

// A float's bits as a uint whose unsigned order is the float order (negative floats flipped), so
// atomicMin/atomicMax on uints give float min/max.
uint ordered(float f) {
    uint u = floatBitsToUint(f);
    return (u & 0x80000000u) != 0u ? ~u : u | 0x80000000u;
}
float unordered(uint u) {
    return uintBitsToFloat((u & 0x80000000u) != 0u ? u & 0x7FFFFFFFu : ~u);
}

// As the tile pass's lists: point lights from the array's start, spot lights from its end.
shared uint tile_lo[3];
shared uint tile_hi[3];
shared uint shared_points;
shared uint shared_spots;
shared uint shared_lights[SHARED_TILE_LIGHTS];

// Every invocation of the workgroup calls this (it has barriers): `geometry` and `P` are its pixel
// `px`'s. A workgroup may be part of its tile, fewer rows (LightLoop::workgroup, on a device of fewer
// than 256 invocations): each invocation then also bounds the pixels of its column in the tile's
// other rows, so that every workgroup of a tile has the whole tile's bounds and lists the same lights.
void build_shared_tile_lists(bool geometry, vec3 P, ivec2 px, uint first_local, uint first_spot) {
    // 1. The tile's bounds: min/max of its pixels' positions (pixels without geometry don't count).
    if (gl_LocalInvocationIndex == 0u) {
        for (int i = 0; i < 3; ++i) { tile_lo[i] = 0xFFFFFFFFu; tile_hi[i] = 0u; }
        shared_points = 0u;
        shared_spots = 0u;
    }
    barrier();
    // The workgroup's rows are a band of the tile (TILE divisible by them): this invocation's pixel
    // and those under and over it a band's height apart. The same count for every invocation.
    int rows = int(gl_WorkGroupSize.y);
    for (int band = 0; band < TILE / rows; ++band) {
        ivec2 q = ivec2(px.x, px.y - px.y % TILE + int(gl_LocalInvocationID.y) + band * rows);
        bool g = geometry;
        vec3 p = P;
        if (q.y != px.y) {
            g = q.x < int(params.size.x) && q.y < int(params.size.y) && imageLoad(g_material, q).x != NO_GEOMETRY;
            p = g ? decode_position(imageLoad(g_position, q), q) : vec3(0.0);
        }
        // Reduce within the subgroup first, then one shared atomic per subgroup (not per pixel).
        for (int i = 0; i < 3; ++i) {
            uint lo = subgroupMin(g ? ordered(p[i]) : 0xFFFFFFFFu);
            uint hi = subgroupMax(g ? ordered(p[i]) : 0u);
            if (subgroupElect()) { atomicMin(tile_lo[i], lo); atomicMax(tile_hi[i], hi); }
        }
    }
    barrier();
    // 2. Each invocation tests every (workgroup size)th point or spot light against the bounds and appends the
    // survivors to its kind's list (the host orders the buffer: directional, point, spot).
    if (tile_hi[0] != 0u) {
        vec3 lo = vec3(unordered(tile_lo[0]), unordered(tile_lo[1]), unordered(tile_lo[2]));
        vec3 hi = vec3(unordered(tile_hi[0]), unordered(tile_hi[1]), unordered(tile_hi[2]));
        uint i = first_local + gl_LocalInvocationIndex;
        if (i < light_count()) do {
            bool spot = SCENE_HAS_SPOT && i >= first_spot;
            if (local_light_reaches_box(lights[i], spot, lo, hi)) {
                // Both lists together past SHARED_TILE_LIGHTS make the tile "full": the slots
                // written then may collide, but are not read.
                uint slot;
                if (spot) slot = atomicAdd(shared_spots, 1u); else slot = atomicAdd(shared_points, 1u);
                if (slot < SHARED_TILE_LIGHTS) shared_lights[spot ? SHARED_TILE_LIGHTS - 1u - slot : slot] = i;
            }
        } while ((i += gl_WorkGroupSize.x * gl_WorkGroupSize.y) < light_count());
    }
    barrier();
}

#else
// Without subgroup operations there is no in-pass culling: the host refuses Culling::InPass there
// (src/passes/needs.rs), so CULLING is never CULLING_IN_PASS and these only keep lighting.comp's
// one body compiling.
const uint shared_points = 0u;
const uint shared_spots = 0u;
const uint shared_lights[1] = uint[1](0u);
void build_shared_tile_lists(bool geometry, vec3 P, ivec2 px, uint first_local, uint first_spot) {}
#endif

#endif
