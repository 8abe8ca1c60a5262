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
// Its steps bound the max-mip's windows and it is exact at 6 and 3; its soft shadows sample the
// light ray, at relief's default steps (with 6 and 3 they missed whole walls).
#define SHADOW_MAX_STEPS 32
#define SHADOW_MIN_STEPS 8
#include "common/relief_finish.glsl"

void main() {
    beginSurface();
    TangentFrame f = tangentFrame();
    ReliefRay ray = reliefRay(f);
    finishRelief(f, ray, safeSearch(ray, viewSteps(ray)));
}
