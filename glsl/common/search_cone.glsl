// Cone stepping (Dummer 2006) on the conservative cone map of wgsl/cone_map.wgsl, with Bán et
// al.'s (EGSR 2024) two robustness fixes for the bilinear surface: cones built over texel
// footprints (apex at the 3x3 footprint maximum), and a minimum step to the footprint's wall
// while the ray is above the footprint's own maximum. Where the ray is below that maximum the
// footprint is tested exactly (ray x bilinear patch), so the search never overshoots; when the
// step budget runs out it stops short of the surface, as cone stepping does.
#include "common/refine_exact.glsl"

float coneSearch(ReliefRay ray, int budget) {
    TexelRay r = texelRay(ray);
    float travel = length(ray.delta * material.tiling);  // uv per unit t
    float t = 0.0;
    Hold hold = holdNowhere();
    int i = 0;
    while (i < budget && t < 1.0) {
        // Step to the next footprint the ray is below the maximum of; its exact test stays out
        // of this loop (see search_maxmip.glsl).
        vec2 lo = vec2(0.0);
        float tExit = 0.0;
        bool below = false;
        for (; i < budget && t < 1.0; i++) {
            lo = floor(heldPosition(r, t, hold));
            ivec2 cell = ivec2(lo);
            if (leftTile(cell, r.size)) {
                return OFF_TILE;
            }
            reliefFetches += 1;
            vec3 cone = texelFetch(coneMap, tileTexel(cell, r.size), 0).rgb;  // ratio, apex H, max H
            tExit = max(cellExit(r, lo, 1.0), t);
            float dMax = 1.0 - cone.z;   // depth of the footprint's highest point
            if (t < dMax) {
                // Safe: inside the cone (apex at depth 1 - cone.y) and, within this footprint,
                // anywhere above its maximum.
                float coneStep = cone.x * max(1.0 - cone.y - t, 0.0) / (cone.x + travel);
                float wallStep = min(dMax, tExit) - t;
                if (coneStep > wallStep) {
                    t += coneStep;
                    hold = holdNowhere();
                } else if (dMax < tExit) {
                    t = dMax;               // still in this footprint, now level with its maximum
                    hold = holdIn(lo, 1.0);
                } else {
                    t = tExit;
                    hold = holdIn(nextCell(r, lo, 1.0), 1.0);
                }
                continue;
            }
            below = true;
            i++;
            break;
        }
        if (!below) {
            break;
        }
        if (exactFootprint(r, lo, t, tExit, hold)) {
            return t;
        }
    }
    return walkRest(r, t);   // the budget ran out above the surface (long grazing rays, deep relief)
}
