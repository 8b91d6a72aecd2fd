// light_culling.glsl — does a light reach any point of a box? Used per 16×16 tile by tile_culling.comp
// (tiled deferred shading: Andersson, GDC 2011; Olsson & Assarsson 2011).
//
// The tile's bounds are the axis-aligned box of the camera-relative G-buffer positions of its pixels:
// it contains the tile's depth range inside the tile's frustum, and is usually far tighter than the
// frustum slab at depth discontinuities' flat sides. A light is culled when its sphere of influence
// (radius = light.atten.w, the cull radius computed on the host; 0 = unbounded) misses the box, or, for
// spots, when its cone misses the box's bounding sphere (Wronski 2016, "Cull that cone").

#ifndef ILLUME_LIGHT_CULLING_GLSL
#define ILLUME_LIGHT_CULLING_GLSL

bool sphere_hits_box(vec3 c, float r, vec3 lo, vec3 hi) {
    vec3 d = c - clamp(c, lo, hi);
    return dot(d, d) <= r * r;
}

bool cone_hits_sphere(vec3 tip, vec3 dir, float cos_half, float range, vec3 center, float radius) {
    vec3 v = center - tip;
    float len2 = dot(v, v);
    float along = dot(v, dir);
    float sin_half = sqrt(max(0.0, 1.0 - cos_half * cos_half));
    float closest = cos_half * sqrt(max(0.0, len2 - along * along)) - along * sin_half;
    bool outside_angle = closest > radius;
    bool beyond_range = range > 0.0 && along > radius + range;
    bool behind = along < -radius;
    return !(outside_angle || beyond_range || behind);
}

// A point light (`spot` false) or spot light: directional lights reach every tile and are not tested.
bool local_light_reaches_box(Light light, bool spot, vec3 lo, vec3 hi) {
    float r = light.atten.w;
    if (r > 0.0 && !sphere_hits_box(light.position.xyz, r, lo, hi)) return false;
    if (spot) {
        vec3 center = 0.5 * (lo + hi);
        float radius = 0.5 * length(hi - lo);
        return cone_hits_sphere(light.position.xyz, light.direction.xyz, light.spot.x, r, center, radius);
    }
    return true;
}

#endif
