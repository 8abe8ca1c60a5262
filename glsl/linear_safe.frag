#version 450
// linear_safe: the linear search's steps, each bounded by the max-mip, and an exact ray x
// bilinear-patch walk in the steps that may meet the surface: exact, and it never skips.
// Tevs, Ihrke, Seidel, "Maximum mipmaps for fast, accurate, and scalable dynamic height field
// rendering", I3D 2008; Policarpo, Oliveira, Comba, "Real-time relief mapping on arbitrary
// polygonal surfaces", I3D 2005 (the march).
#include "common/bindings.glsl"
#include "common/varyings.glsl"
#include "common/relief_ray.glsl"
#include "common/search_safe.glsl"
#include "common/relief_finish.glsl"

void main() {
    beginSurface();
    TangentFrame f = tangentFrame();
    ReliefRay ray = reliefRay(f);
    finishRelief(f, ray, safeSearch(ray, viewSteps(ray)));
}
