#version 450
// relaxed_cone: relaxed cone stepping, then binary refinement.
// Policarpo & Oliveira, "Relaxed cone stepping for relief mapping", GPU Gems 3, ch. 18, 2007.
#include "common/bindings.glsl"
#include "common/varyings.glsl"
#include "common/relief_ray.glsl"
#include "common/search_relaxed.glsl"
#include "common/refine.glsl"
#include "common/relief_finish.glsl"

void main() {
    beginSurface();
    TangentFrame f = tangentFrame();
    ReliefRay ray = reliefRay(f);
    Bracket b = relaxedConeSearch(ray, material.iterations);
    finishRelief(f, ray, binaryRefine(ray, b, material.refineSteps));
}
