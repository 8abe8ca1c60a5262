#version 450
// cone: cone step mapping with a conservative cone map, robust under bilinear filtering.
// Dummer, "Cone step mapping: an iterative ray-heightfield intersection algorithm", 2006;
// Bán, Valasek, Bálint, Vad, "Robust cone step mapping", EGSR 2024.
#include "common/bindings.glsl"
#include "common/varyings.glsl"
#include "common/relief_ray.glsl"
#include "common/search_cone.glsl"
#include "common/relief_finish.glsl"

void main() {
    beginSurface();
    TangentFrame f = tangentFrame();
    ReliefRay ray = reliefRay(f);
    finishRelief(f, ray, coneSearch(ray, material.iterations));
}
