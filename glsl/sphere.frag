#version 450
// sphere: sphere tracing through a conservative 3-D distance map.
// Donnelly, "Per-pixel displacement mapping with distance functions", GPU Gems 2, ch. 8, 2005.
#include "common/bindings.glsl"
#include "common/varyings.glsl"
#include "common/relief_ray.glsl"
#include "common/search_sphere.glsl"
#include "common/relief_finish.glsl"

void main() {
    beginSurface();
    TangentFrame f = tangentFrame();
    ReliefRay ray = reliefRay(f);
    finishRelief(f, ray, sphereSearch(ray, material.iterations));
}
