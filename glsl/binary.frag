#version 450
// binary: bisection between the slab's entry (t = 0) and exit (t = 1) alone. It finds a
// crossing, not the first one, so thin features in front of deeper ones are skipped.
// Policarpo, Oliveira, Comba, I3D 2005 (the binary stage, here without the linear one).
#include "common/bindings.glsl"
#include "common/varyings.glsl"
#include "common/relief_ray.glsl"
#include "common/refine.glsl"
#include "common/relief_finish.glsl"

void main() {
    beginSurface();
    TangentFrame f = tangentFrame();
    ReliefRay ray = reliefRay(f);
    finishRelief(f, ray, binarySearch(ray, material.refineSteps));
}
