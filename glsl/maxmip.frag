#version 450
// maxmip: hierarchical max-mip tracing ending in an exact ray x bilinear-patch intersection.
// Tevs, Ihrke, Seidel, "Maximum mipmaps for fast, accurate, and scalable dynamic height field
// rendering", I3D 2008; Oh, Ki, Lee, "Pyramidal displacement mapping", VRST 2006.
#include "common/bindings.glsl"
#include "common/varyings.glsl"
#include "common/relief_ray.glsl"
#include "common/search_maxmip.glsl"
#include "common/relief_finish.glsl"

void main() {
    beginSurface();
    TangentFrame f = tangentFrame();
    ReliefRay ray = reliefRay(f);
    finishRelief(f, ray, maxmipSearch(ray, material.iterations));
}
