// scene_data.glsl — the scene's vertex and index buffers read as storage buffers by the per-vertex and
// per-triangle lighting passes. Vertices are VERTEX_WORDS-word records (vec3 position, vec3 normal,
// uint material; src/scene/mod.rs Vertex, its offsets checked there against src/gpu/interface.rs),
// read as a float array because std430 would pad a vec3 to 16 bytes.

#ifndef ILLUME_SCENE_DATA_GLSL
#define ILLUME_SCENE_DATA_GLSL

vec3 vertex_position(uint i) {
    uint b = i * VERTEX_WORDS + VERTEX_POSITION;
    return vec3(vertex_data[b], vertex_data[b + 1u], vertex_data[b + 2u]);
}

vec3 vertex_normal(uint i) {
    uint b = i * VERTEX_WORDS + VERTEX_NORMAL;
    return vec3(vertex_data[b], vertex_data[b + 1u], vertex_data[b + 2u]);
}

uint vertex_material(uint i) {
    return floatBitsToUint(vertex_data[i * VERTEX_WORDS + VERTEX_MATERIAL]);
}

#endif
