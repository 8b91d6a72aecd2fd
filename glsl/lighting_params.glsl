// lighting_params.glsl — what the tile culling pass (tile_culling.comp) and the lighting pass
// (lighting.comp) share: their push constants (LightingParams in src/gpu/types.rs), the layout of
// the tiles' light lists, the G-buffer position decode, and uniform light loads. Include after
// lighting.glsl and gbuffer_encoding.glsl, with `g_position` and `lights` declared.

#ifndef ILLUME_LIGHTING_PARAMS_GLSL
#define ILLUME_LIGHTING_PARAMS_GLSL

#if SUBGROUPS == SUBGROUPS_USED
#extension GL_KHR_shader_subgroup_ballot : require
#endif

layout(push_constant) uniform Params {
    vec4 ambient;      // rgb: I_a
    vec4 background;   // rgb: colour of pixels with no geometry
    uvec4 size;        // x, y: image size; z: tiles per row of the dispatched rectangle; w: its origin, x | y << RECT_ORIGIN_SHIFT
    uvec4 counts;      // x: directional, y: point, z: spot lights (the buffer's order); w: tile list capacity
    // For POSITION_DEPTH: the camera's axes (camera-to-world rotation columns) and its projection:
    // x, y = tan(half fov) × aspect, tan(half fov) — or xmag, ymag when z = 1 (orthographic).
    vec4 right;
    vec4 up;
    vec4 back;
    vec3 projection;
    // This dispatch's first workgroup in the whole grid, x | y << RECT_ORIGIN_SHIFT: a grid past the
    // device's maxComputeWorkGroupCount is dispatched in pieces (Pipeline::pieces), each pushing its own.
    uint first_group;
} params;

// The invocation's workgroup and place in the whole grid, whichever piece of it was dispatched.
uvec2 workgroup_id() {
    uvec2 first = uvec2(params.first_group & ((1u << RECT_ORIGIN_SHIFT) - 1u), params.first_group >> RECT_ORIGIN_SHIFT);
    return gl_WorkGroupID.xy + first;
}
uvec2 global_id() {
    return workgroup_id() * gl_WorkGroupSize.xy + gl_LocalInvocationID.xy;
}

// Tiled culling works on TILE × TILE pixel tiles, numbered row by row over the dispatched rectangle
// (size.z per row).
// Each tile's list in the tile-list buffer: [point count, spot count, capacity entries]; point
// lights fill the entries from the front, spot lights from the back, so that the lighting pass can
// loop over each kind with only its code. Counts over the capacity mean "full": the lighting pass
// then loops over every light of each kind (slower, never wrong).
uint tile_list_base(uint tile) {
    return tile * (TILE_LIST_HEADER_WORDS + params.counts.w);
}

uint light_count() {
    return params.counts.x + params.counts.y + params.counts.z;
}

ivec2 rect_origin() {
    return ivec2(params.size.w & ((1u << RECT_ORIGIN_SHIFT) - 1u), params.size.w >> RECT_ORIGIN_SHIFT);
}

// The camera-relative position of pixel `px` from its G-buffer position texel.
vec3 decode_position(vec4 e, ivec2 px) {
#if POSITION_ENCODING == POSITION_DEPTH
    // The pixel centre's ray, as camera.rs defines it (View::pixel_ray), at view depth e.x.
    vec2 ndc = (vec2(px) + 0.5) / vec2(params.size.xy) * 2.0 - 1.0;
    float z = e.x;
    vec2 xy = params.projection.z > 0.5 ? ndc * params.projection.xy : ndc * params.projection.xy * z;
    return mat3(params.right.xyz, params.up.xyz, params.back.xyz) * vec3(xy.x, -xy.y, -z);
#else
    return e.xyz;
#endif
}

// Light `i` of the storage buffer, for an `i` that is the same in every invocation (a loop counter,
// an entry of a tile's list). lavapipe (Mesa 22.3's gallivm) loads a storage-buffer element whose
// index it cannot prove uniform in a loop over the lanes; with the first lane's index broadcast,
// every lane loads the same words, which measured faster (docs/performance.md, "Uniform light
// loads"). The lighting pass's loops read the uniform buffer instead where the lights fit.
// The SUBGROUPS_NONE variant (devices without subgroup ballot) loads plainly: the same light.
Light light_at(uint i) {
#if SUBGROUPS == SUBGROUPS_USED
    return lights[subgroupBroadcastFirst(i)];
#else
    return lights[i];
#endif
}

#endif
