// Safe linear search: the steps of relief's linear search, but each step is tested against the
// max-mip instead of sampled. The level whose cells are at least one step long holds, in the
// (at most 2 x 2) cells a step crosses, every footprint the step passes over, so where the ray
// stays above their maximum the step is empty; only the other steps are walked patch by patch
// (refine_exact.glsl). Exact: nothing between two samples is skipped. Tevs, Ihrke, Seidel 2008
// (the max-mip and the ray x bilinear-patch test); Policarpo, Oliveira, Comba 2005 (the march).
#include "common/refine_exact.glsl"

// The maximum of level-`level` cell `cell`. A repeating map's ray is kept over the tile (below),
// so its cells line up with the max-mip's; where a step reaches past a non-power-of-two tile,
// whose cells line up nowhere else, the whole map's maximum bounds it.
float cellMax(ivec2 cell, int level, int top, ivec2 size) {
    bool fills = size == ivec2(1 << top);   // a power-of-two square: its cells wrap onto its own
    bool offTile = any(lessThan(cell, ivec2(0))) || any(greaterThanEqual(cell << level, size));
    if (mapsRepeat() && !fills && offTile) {
        return texelFetch(maxMipMap, ivec2(0), top).r;
    }
    return texelFetch(maxMipMap, wrapTexel(cell, ivec2((1 << top) >> level)), level).r;
}

float safeSearch(ReliefRay ray, int steps) {
    TexelRay r = texelRay(ray);
    int top = material.maxMipLevels - 1;
    float dt = 1.0 / float(steps);
    float reach = max(abs(r.dx.x), abs(r.dx.y)) * dt;   // texels one step travels, per axis at most
    int level = clamp(int(ceil(log2(max(reach, 1.0)))), 0, top);
    float cellSize = float(1 << level);
    float t = 0.0;
    for (int i = 0; i < steps; i++) {
        float t1 = t + dt;
        vec2 a = r.x0 + t * r.dx;
        if (leftTile(ivec2(floor(a)), r.size)) {
            return OFF_TILE;
        }
        if (mapsRepeat()) {   // whole tiles off: the step starts over the tile itself
            vec2 shift = floor(a / vec2(r.size)) * vec2(r.size);
            r.x0 -= shift;
            a -= shift;
        }
        vec2 b = r.x0 + t1 * r.dx;
        ivec2 c0 = ivec2(floor(min(a, b) / cellSize)), c1 = ivec2(floor(max(a, b) / cellSize));
        float highest = 0.0;
        for (int y = c0.y; y <= c1.y; y++) {
            for (int x = c0.x; x <= c1.x; x++) {
                reliefFetches += 1;
                highest = max(highest, cellMax(ivec2(x, y), level, top, r.size));
            }
        }
        float dMin = 1.0 - highest;
        if (t1 > dMin) {   // the step may meet the surface: look
            float hit = walkPatches(r, max(t, dMin), min(t1, 1.0));
            if (hit >= 0.0) {
                return hit;
            }
        }
        t = t1;
    }
    return 1.0;
}
