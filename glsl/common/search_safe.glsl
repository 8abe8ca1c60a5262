// Safe linear search: the steps of relief's linear search, but each step is tested against the
// max-mip instead of sampled. At the level whose cells are at least one step long, a step
// crosses at most the 2 x 2 cells from its start's cell toward the ray's direction, which hold
// every footprint it passes over; the window max-mip (wgsl/window_max.wgsl) keeps their maximum
// per cell and direction, so one fetch bounds the step. Where the ray stays above it the step is
// empty; only the other steps are walked patch by patch (refine_exact.glsl). Exact: nothing
// between two samples is skipped. Tevs, Ihrke, Seidel 2008 (the max-mip and the ray x
// bilinear-patch test); Policarpo, Oliveira, Comba 2005 (the march).
#include "common/refine_exact.glsl"

float safeSearch(ReliefRay ray, int steps) {
    TexelRay r = texelRay(ray);
    int top = material.maxMipLevels - 1;
    // A step must stay within what the patch walk covers (MAX_BRACKET_PATCHES patches: a step
    // of n texels per axis crosses at most 2n + 1), or a flagged step would be walked only in
    // part and the rest of it skipped. Only very long rays (grazing, deep relief) need more.
    float travel = max(abs(r.dx.x), abs(r.dx.y));
    steps = max(steps, int(ceil(travel / float(MAX_BRACKET_PATCHES / 2 - 1))));
    float dt = 1.0 / float(steps);
    float reach = travel * dt;   // texels one step travels, per axis at most
    int level = clamp(int(ceil(log2(max(reach, 1.0)))), 0, top);
    float cellSize = float(1 << level);
    // The window max-mip's channel for the ray's direction: cells toward it from a step's start.
    vec4 quadrant = r.dx.x >= 0.0 ? (r.dx.y >= 0.0 ? vec4(1, 0, 0, 0) : vec4(0, 0, 1, 0))
                                  : (r.dx.y >= 0.0 ? vec4(0, 1, 0, 0) : vec4(0, 0, 0, 1));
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
        ivec2 cell = maxmipTexel(ivec2(floor(a / cellSize)), level, r.size);
        reliefFetches += 1;
        float highest = dot(texelFetch(windowMaxMap, cell, level), quadrant);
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
