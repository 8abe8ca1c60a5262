#version 450
// parallax_limit: parallax with offset limiting, uv' = uv - d(uv) * V.xy.
// Welsh, "Parallax mapping with offset limiting", Infiscape tech. report, 2004.
#include "common/bindings.glsl"
#include "common/varyings.glsl"
#include "common/relief_ray.glsl"
#include "common/search_parallax.glsl"
#include "common/relief_finish.glsl"

void main() {
    beginSurface();
    TangentFrame f = tangentFrame();
    ReliefRay ray = reliefRay(f);
    finishRelief(f, ray, parallaxLimited(ray));
}
