#version 450
// secant: linear search, then secant refinement (parallax occlusion mapping).
// Tatarchuk, "Dynamic parallax occlusion mapping with approximate soft shadows", I3D 2006;
// Risser, Shah, Pattanaik, "Faster relief mapping using the secant method", JGT 12(3), 2007.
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
    finishRelief(f, ray, secantRefine(ray, linearSearch(ray, viewSteps(ray)), material.refineSteps));
}
