#version 450
// parallax: uv' = uv - d(uv) * V.xy / V.z, one height lookup.
// Kaneko et al., "Detailed shape representation with parallax mapping", ICAT 2001.
#include "common/bindings.glsl"
#include "common/varyings.glsl"
#include "common/relief_ray.glsl"
#include "common/search_parallax.glsl"
#include "common/relief_finish.glsl"

void main() {
    beginSurface();
    TangentFrame f = tangentFrame();
    ReliefRay ray = reliefRay(f);
    finishRelief(f, ray, parallaxKaneko(ray));
}
