#version 450
// parallax_slope: parallax that uses the local slope (the normal) to correct the offset.
// Premecz, "Iterative parallax mapping with slope information", CESCG 2006.
#include "common/bindings.glsl"
#include "common/varyings.glsl"
#include "common/relief_ray.glsl"
#include "common/search_parallax.glsl"
#include "common/relief_finish.glsl"

void main() {
    beginSurface();
    TangentFrame f = tangentFrame();
    ReliefRay ray = reliefRay(f);
    finishRelief(f, ray, parallaxSlopeStep(ray, 0.0));
}
