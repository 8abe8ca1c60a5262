// The relief ray in texel coordinates of the height map, for the tracers that walk texel
// footprints (max-mip, cone stepping, sphere tracing) and the exact refinements that walk
// patches (relief_exact, linear_safe): X(t) = x0 + t * dx, footprint i = [i, i + 1).
// Also the exact intersection of the ray with the bilinear surface inside one footprint
// (Tevs et al. 2008; the ray x bilinear patch test of Ramsey, Potter, Hansen, JGT 2004).

struct TexelRay {
    vec2 x0;    // texel coordinates at t = 0
    vec2 dx;    // texel travel per unit t
    ivec2 size; // height map size
};

TexelRay texelRay(ReliefRay ray) {
    vec2 size = material.heightSize.xy;
    return TexelRay(ray.uv0 * material.tiling * size, ray.delta * material.tiling * size, ivec2(size));
}

// p modulo size, non-negative. (Float mod is exact for texel indices; naga's SPIR-V reader
// rejects glslang's signed-integer remainder here.)
ivec2 wrapTexel(ivec2 p, ivec2 size) {
    return ivec2(mod(vec2(p), vec2(size)));
}

// A texel index into one tile: wrapped when the maps repeat, else clamped to the edge.
ivec2 tileTexel(ivec2 p, ivec2 size) {
    if (mapsRepeat()) {
        return wrapTexel(p, size);
    }
    return min(max(p, ivec2(0)), size - ivec2(1));
}

// Where the max-mip (and the window max-mip) hold level-`level` cell `cell`: a repeating map's
// cells wrap within the level's padded power-of-two square (the tracers keep the ray over the
// tile, where the cells line up); a clamped map's past its edge hold the edge texels, which its
// last cell bounds.
ivec2 maxmipTexel(ivec2 cell, int level, ivec2 size) {
    if (mapsRepeat()) {
        return wrapTexel(cell, ivec2((1 << (material.maxMipLevels - 1)) >> level));
    }
    return min(max(cell, ivec2(0)), (size - ivec2(1)) >> level);
}

// What a tracer returns when the ray leaves a clamped tile: a depth past the slab's floor. The
// ray goes on away from the tile, so finishRelief's tile test discards the fragment; the wall
// itself would round to uv 0 or 1 and pass.
const float OFF_TILE = 2.0;

// Whether footprint `cell` lies outside the tile of the standard plane, its maps not repeating:
// the ray has left it. (On other meshes the search goes on over the clamped edge texels. Where
// the maps repeat, the search wraps them and finishRelief's uv test ends a ray off the tile.)
bool leftTile(ivec2 cell, ivec2 size) {
    return clampsToTile() && !mapsRepeat() && (any(lessThan(cell, ivec2(0))) || any(greaterThanEqual(cell, size)));
}

// t where the ray meets the far wall of the cell [lo, lo + cellSize), per axis.
vec2 wallTimes(TexelRay r, vec2 lo, float cellSize) {
    vec2 wall = lo + step(vec2(0.0), r.dx) * cellSize;
    vec2 tWall = vec2(1e30);
    if (abs(r.dx.x) > 1e-12) tWall.x = (wall.x - r.x0.x) / r.dx.x;
    if (abs(r.dx.y) > 1e-12) tWall.y = (wall.y - r.x0.y) / r.dx.y;
    return tWall;
}

// t where the ray leaves the cell [lo, lo + cellSize) it is in.
float cellExit(TexelRay r, vec2 lo, float cellSize) {
    vec2 tWall = wallTimes(r, lo, cellSize);
    return min(tWall.x, tWall.y);
}

// The lower corner of the cell across the wall the ray leaves the cell at `lo` by: a DDA step.
vec2 nextCell(TexelRay r, vec2 lo, float cellSize) {
    vec2 tWall = wallTimes(r, lo, cellSize);
    vec2 across = tWall.x < tWall.y ? vec2(sign(r.dx.x), 0.0) : vec2(0.0, sign(r.dx.y));
    return lo + across * cellSize;
}

// Where a walk holds the ray: after the ray steps onto the wall into a cell, its position is
// clamped into that cell, since floor() of a point on (or a hair past) the wall can round back
// into the cell it left on a grazing ray, whose position along the crossing axis barely moves.
struct Hold {
    vec2 lo;
    vec2 hi;
};

Hold holdNowhere() {
    return Hold(vec2(-1e30), vec2(1e30));
}

Hold holdIn(vec2 lo, float cellSize) {
    return Hold(lo, lo + cellSize - 1e-3);
}

// What of the cell at `lo` the ray may be in once it has stepped into it: its sides toward the
// ray's travel open, as t only grows, so a later t may carry the ray on through them but never
// back behind the wall it came in by.
Hold holdAhead(TexelRay r, vec2 lo, float cellSize) {
    Hold hold = holdIn(lo, cellSize);
    if (r.dx.x > 0.0) hold.hi.x = 1e30;
    if (r.dx.x < 0.0) hold.lo.x = -1e30;
    if (r.dx.y > 0.0) hold.hi.y = 1e30;
    if (r.dx.y < 0.0) hold.lo.y = -1e30;
    return hold;
}

// Both holds at once.
Hold holdBoth(Hold a, Hold b) {
    return Hold(max(a.lo, b.lo), min(a.hi, b.hi));
}

vec2 heldPosition(TexelRay r, float t, Hold hold) {
    return clamp(r.x0 + t * r.dx, hold.lo, hold.hi);
}

// The heights at the four texel centres of the patch with lower-left texel centre p, (p, p + x,
// p + y, p + xy), in one fetch of the patch map. Any p of a repeating map wraps into the tile;
// a clamped map's patches past its edge repeat the edge's, so p clamps to [-1, size - 1].
vec4 patchCorners(ivec2 p, ivec2 size) {
    reliefFetches += 1;
    ivec2 q = mapsRepeat() ? wrapTexel(p, size) : min(max(p, ivec2(-1)), size - ivec2(1));
    return texelFetch(patchMap, q + ivec2(1), 0);
}

// First t in [ta, tb] where the ray meets the bilinear patch with lower-left texel centre `p`
// (or -1): along the ray H is quadratic in t, so the crossing t = 1 - H(t) is a quadratic root.
float intersectPatch(TexelRay r, ivec2 p, float ta, float tb) {
    vec4 h = patchCorners(p, r.size);
    float h00 = h.x, h10 = h.y, h01 = h.z, h11 = h.w;
    // Fractional position inside the patch at ta, and its rate; s = t - ta keeps float32 exact.
    vec2 f = r.x0 + ta * r.dx - 0.5 - vec2(p);
    vec2 df = r.dx;
    float e1 = h10 - h00, e2 = h01 - h00, e3 = h00 - h10 - h01 + h11;
    float c = h00 + e1 * f.x + e2 * f.y + e3 * f.x * f.y;          // H at s = 0
    float b = e1 * df.x + e2 * df.y + e3 * (f.x * df.y + f.y * df.x);
    float a = e3 * df.x * df.y;
    // g(s) = (ta + s) - (1 - H(s)) = a s^2 + (b + 1) s + (ta - 1 + c)
    float g0 = ta - 1.0 + c;
    if (g0 >= 0.0) {
        return ta;
    }
    float B = b + 1.0;
    float len = tb - ta;
    float root = -1.0;
    if (abs(a) < 1e-9) {
        if (B > 0.0) root = -g0 / B;
    } else {
        float disc = B * B - 4.0 * a * g0;
        if (disc >= 0.0) {
            float q = -0.5 * (B + (B >= 0.0 ? 1.0 : -1.0) * sqrt(disc));
            float r1 = q / a;
            float r2 = abs(q) > 1e-20 ? g0 / q : -1.0;
            float lo = min(r1, r2), hi = max(r1, r2);
            root = lo >= 0.0 ? lo : hi;
        }
    }
    return (root >= 0.0 && root <= len) ? ta + root : -1.0;
}

// First hit inside footprint `cell` between ta and tb (or -1). The footprint spans parts of up
// to four bilinear patches, split where the ray crosses the lines through its texel centre.
float intersectFootprint(TexelRay r, ivec2 cell, float ta, float tb) {
    vec2 centre = vec2(cell) + 0.5;
    float tx = abs(r.dx.x) > 1e-12 ? (centre.x - r.x0.x) / r.dx.x : -1.0;
    float ty = abs(r.dx.y) > 1e-12 ? (centre.y - r.x0.y) / r.dx.y : -1.0;
    float s1 = clamp(min(tx, ty) < ta ? max(tx, ty) : min(tx, ty), ta, tb);
    float s2 = clamp(max(tx, ty), s1, tb);
    float bounds[4] = float[4](ta, s1, s2, tb);
    for (int k = 0; k < 3; k++) {
        float a = bounds[k], b = bounds[k + 1];
        if (b <= a && k > 0) continue;
        vec2 mid = r.x0 + 0.5 * (a + b) * r.dx;
        float hit = intersectPatch(r, ivec2(floor(mid - 0.5)), a, b);
        if (hit >= 0.0) return hit;
    }
    return -1.0;
}

// The step the footprint tracers share where their bound gives no room: test the footprint at
// `lo` exactly from t to its exit. On a hit, t is the hit and the result true; on a miss the
// ray moves onto the wall into the next footprint and is held there.
bool exactFootprint(TexelRay r, vec2 lo, inout float t, float tExit, inout Hold hold) {
    float hit = intersectFootprint(r, ivec2(lo), t, min(tExit, 1.0));
    if (hit >= 0.0) {
        t = hit;
        return true;
    }
    t = tExit;
    // Pin only the wall behind the ray (as a skip does): a closed box in the next texel would
    // hold a ray that max-mip then moves on by a coarser level's maximum back in that texel,
    // where the patch test extrapolates a hit in front of the surface.
    hold = holdAhead(r, nextCell(r, lo, 1.0), 1.0);
    return false;
}
