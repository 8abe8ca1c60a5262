#version 450
// parallax_iter: iterative parallax, the slope step repeated --iters times.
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
    finishRelief(f, ray, parallaxIterative(ray, material.iterations));
}
