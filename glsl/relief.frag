#version 450
// relief: linear search, then binary refinement.
// Policarpo, Oliveira, Comba, "Real-time relief mapping on arbitrary polygonal surfaces",
// I3D 2005.
#include "common/bindings.glsl"
#include "common/varyings.glsl"
#include "common/relief_ray.glsl"
#include "common/search_linear.glsl"
#include "common/refine.glsl"
#include "common/relief_finish.glsl"

void main() {
    beginSurface();
    TangentFrame f = tangentFrame();
    ReliefRay ray = reliefRay(f);
    finishRelief(f, ray, binaryRefine(ray, linearSearch(ray, viewSteps(ray)), material.refineSteps));
}
