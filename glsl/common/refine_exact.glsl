// Exact refinement of a linear search's bracket: walk the bilinear patches the ray crosses
// between the bracket's ends, nearest first, and return the first crossing of the exact
// bilinear surface (the ray x bilinear patch test of texel_ray.glsl, Tevs et al. 2008).
// The linear search bounds how far the walk goes: a bracket is 1 / steps of the ray, a few
// patches at most, so this costs about what a binary refinement does and returns the first
// crossing inside the bracket, where bisection returns *a* crossing of it to within 2^-steps.
// What the linear search skipped before the bracket stays skipped (relief's hit/miss).
#include "common/texel_ray.glsl"

// What includes this has the patch map: its hard shadows are traced exactly too (shadow.glsl).
#define SHADOW_EXACT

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

// A long walk's bound: MAX_WALK_PIECES walks of MAX_BRACKET_PATCHES patches, about 500 texels of
// travel. (A ray grazing a tiled map may cross thousands; a CPU rasteriser's group runs as long
// as its longest lane, and past this the frame would stall.)
const int MAX_WALK_PIECES = 16;

// The first crossing of the surface between ta and tb (or -1), patch by patch in pieces the walk
// covers whole, at most MAX_WALK_PIECES of them: `reached` is where the walk ended (tb, or short of
// it). With leaveTile, OFF_TILE where a piece starts off a clamped tile.
float walkSpan(TexelRay r, float ta, float tb, bool leaveTile, out float reached) {
    float travel = max(abs(r.dx.x), abs(r.dx.y)) * (tb - ta);
    int pieces = max(1, int(ceil(travel / float(MAX_BRACKET_PATCHES / 2 - 1))));
    float dt = (tb - ta) / float(pieces);
    int walked = min(pieces, MAX_WALK_PIECES);
    reached = walked == pieces ? tb : ta + float(walked) * dt;
    for (int k = 0; k < walked; k++) {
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

// Where a conservative tracer stopped at t, above the surface (its iteration budget spent, or
// t = 1: the floor): the rest of the ray walked exactly, instead of t itself as a false hit tens
// of texels off. A ray too long for the walk's bound ends where the walk did, as it used to.
float walkRest(TexelRay r, float t) {
    if (t >= 1.0) {
        return 1.0;
    }
    float reached;
    float hit = walkSpan(r, t, 1.0, true, reached);
    return hit >= 0.0 ? hit : reached;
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
