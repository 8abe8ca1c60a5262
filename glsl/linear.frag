#version 450
// linear: ray marching through the slab, steps chosen by view angle, no refinement.
// Policarpo, Oliveira, Comba, "Real-time relief mapping on arbitrary polygonal surfaces", I3D 2005
// (the linear stage); steps lerp(max, min, N.V) after Tatarchuk, I3D 2006.
#include "common/bindings.glsl"
#include "common/varyings.glsl"
#include "common/relief_ray.glsl"
#include "common/search_linear.glsl"
#include "common/relief_finish.glsl"

void main() {
    beginSurface();
    TangentFrame f = tangentFrame();
    ReliefRay ray = reliefRay(f);
    finishRelief(f, ray, linearSearch(ray, viewSteps(ray)).below);
}
