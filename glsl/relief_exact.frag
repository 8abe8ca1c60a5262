#version 450
// relief_exact: linear search, then the exact ray x bilinear-patch hit inside its bracket.
// Policarpo, Oliveira, Comba, "Real-time relief mapping on arbitrary polygonal surfaces",
// I3D 2005 (the linear search); Tevs, Ihrke, Seidel, "Maximum mipmaps for fast, accurate, and
// scalable dynamic height field rendering", I3D 2008 (the exact patch intersection).
#include "common/bindings.glsl"
#include "common/varyings.glsl"
#include "common/relief_ray.glsl"
#include "common/search_linear.glsl"
#include "common/refine_exact.glsl"
#include "common/relief_finish.glsl"

void main() {
    beginSurface();
    TangentFrame f = tangentFrame();
    ReliefRay ray = reliefRay(f);
    finishRelief(f, ray, exactRefine(ray, linearSearch(ray, viewSteps(ray))));
}
