#version 450
// normal: the normal from a precomputed normal map (wgsl/surface_maps.wgsl).
// Cohen, Olano, Manocha, "Appearance-preserving simplification", SIGGRAPH 1998.
#include "common/bindings.glsl"
#include "common/varyings.glsl"
#include "common/normals.glsl"
#include "common/surface.glsl"

void main() {
    beginSurface();
    vec3 normal = mappedNormal(texCoordOut * material.tiling);
    finishSurface(tangentFrame(), texCoordOut, posWorld, normal, 1.0, 0.0);
}
