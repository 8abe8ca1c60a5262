// Max-mip (pyramidal) tracing: walk the max-mip from the footprint the ray enters, skipping
// every cell whose maximum the ray passes above (and going up a level where it skips into
// another parent), descending where it may hit, and ending in the exact ray x bilinear-patch
// test at level 0. Exact: it returns the first hit of the bilinear surface.
// Oh, Ki, Lee, "Pyramidal displacement mapping", VRST 2006; Tevs, Ihrke, Seidel,
// "Maximum mipmaps for fast, accurate, and scalable dynamic height field rendering", I3D 2008.
#include "common/refine_exact.glsl"

float maxmipSearch(ReliefRay ray, int budget) {
    TexelRay r = texelRay(ray);
    int top = material.maxMipLevels - 1;
    // From level 0, not the top: from the top, a ray that hits near where it enters comes down
    // through every level first (docs/results.md, fourth round).
    int level = 0;
    float t = 0.0;
    Hold hold = holdNowhere();
    int i = 0;
    while (i < budget && t < 1.0) {
        // Skip and descend to the next footprint the ray is below the maximum of; its exact test
        // stays out of this loop, which a 4x2 group of lanes on lavapipe runs until its last lane
        // is done, the code of every branch any lane takes included.
        vec2 lo = vec2(0.0);
        float tExit = 0.0;
        bool below = false;
        for (; i < budget && t < 1.0; i++) {
            vec2 x = heldPosition(r, t, hold);
            if (mapsRepeat()) {
                // Keep the ray over the tile itself, where the max-mip's cells line up with the
                // tile's (a non-power-of-two map's cells line up nowhere else).
                vec2 shift = floor(x / vec2(r.size)) * vec2(r.size);
                r.x0 -= shift;
                hold.lo -= shift;
                hold.hi -= shift;
                x -= shift;
            }
            float cellSize = float(1 << level);
            lo = floor(x / cellSize) * cellSize;
            ivec2 cell = ivec2(lo) >> level;
            if (leftTile(ivec2(floor(x)), r.size)) {
                return OFF_TILE;
            }
            tExit = cellExit(r, lo, cellSize);
            reliefFetches += 1;
            float dMin = 1.0 - texelFetch(maxMipMap, maxmipTexel(cell, level, r.size), level).r;
            if (t < dMin) {
                if (dMin >= tExit) {
                    // Above the cell's maximum all the way through it: skip it. Look wider
                    // only when the next cell has another parent: going up into this cell's
                    // own parent, which the ray came down through or has reached the maximum
                    // of, would only come down again.
                    vec2 next = nextCell(r, lo, cellSize);
                    hold = holdAhead(r, next, cellSize);
                    t = tExit;
                    if (any(notEqual(ivec2(next) >> (level + 1), cell >> 1))) {
                        level = min(level + 1, top);
                    }
                    continue;
                }
                // The ray reaches the cell's maximum inside it: held in the cell, and still
                // ahead of the wall it last crossed (held in the cell alone, a grazing ray's
                // position could round back behind that wall: 2 pixels of a 192² view were
                // 0.7 texel off that way).
                t = dMin;
                hold = holdBoth(hold, holdIn(lo, cellSize));
            }
            if (level > 0) {
                level -= 1;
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
        level = min(1, top);
    }
    return walkRest(r, t);   // the budget ran out above the surface (long grazing rays, deep relief)
}
