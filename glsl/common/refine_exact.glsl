// Exact refinement of a linear search's bracket: walk the bilinear patches the ray crosses
// between the bracket's ends, nearest first, and return the first crossing of the exact
// bilinear surface (the ray x bilinear patch test of texel_ray.glsl, Tevs et al. 2008).
// The linear search bounds how far the walk goes: a bracket is 1 / steps of the ray, a few
// patches at most, so this costs about what a binary refinement does and returns the first
// crossing inside the bracket, where bisection returns *a* crossing of it to within 2^-steps.
// What the linear search skipped before the bracket stays skipped (relief's hit/miss).
#include "common/texel_ray.glsl"

// Patches are the cells between texel centres: patch p spans texel coordinates [p + 0.5, p + 1.5).
const int MAX_BRACKET_PATCHES = 64;

// The first crossing of the bilinear surface between ta and tb (or -1), patch by patch.
float walkPatches(TexelRay r, float ta, float tb) {
    TexelRay lattice = TexelRay(r.x0 - 0.5, r.dx, r.size);  // patch p is lattice cell [p, p + 1)
    float t = ta;
    Hold hold = holdNowhere();
    for (int i = 0; i < MAX_BRACKET_PATCHES && t < tb; i++) {
        vec2 lo = floor(heldPosition(lattice, t, hold));
        float tExit = min(cellExit(lattice, lo, 1.0), tb);
        float hit = intersectPatch(r, ivec2(lo), t, tExit);
        if (hit >= 0.0) {
            return hit;
        }
        t = tExit;
        hold = holdIn(nextCell(lattice, lo, 1.0), 1.0);
    }
    return -1.0;
}

// The first crossing of the surface between ta and tb (or -1), patch by patch in pieces the walk
// covers whole; with leaveTile, OFF_TILE where a piece starts off a clamped tile.
float walkSpan(TexelRay r, float ta, float tb, bool leaveTile) {
    float travel = max(abs(r.dx.x), abs(r.dx.y)) * (tb - ta);
    int pieces = max(1, int(ceil(travel / float(MAX_BRACKET_PATCHES / 2 - 1))));
    float dt = (tb - ta) / float(pieces);
    for (int k = 0; k < pieces; k++) {
        float a = ta + float(k) * dt;
        if (leaveTile && leftTile(ivec2(floor(r.x0 + a * r.dx)), r.size)) {
            return OFF_TILE;
        }
        float hit = walkPatches(r, a, k == pieces - 1 ? tb : a + dt);
        if (hit >= 0.0) {
            return hit;
        }
    }
    return -1.0;
}

// The rest of a ray from t (above the surface), walked exactly: where a conservative tracer's
// iteration budget ran out, the answer instead of the point it stopped at (which lies above the
// surface: a false hit, tens of texels off).
float walkRest(TexelRay r, float t) {
    float hit = walkSpan(r, t, 1.0, true);
    return hit >= 0.0 ? hit : 1.0;
}

float exactRefine(ReliefRay ray, Bracket b) {
    if (b.below <= b.above) {
        return b.below;  // the ray starts on the surface
    }
    float hit = walkPatches(texelRay(ray), b.above, b.below);
    // No patch crossing found (float rounding between the filtered search samples and the
    // patches, or a bracket longer than the walk): the search's own answer.
    return hit >= 0.0 ? hit : b.below;
}
