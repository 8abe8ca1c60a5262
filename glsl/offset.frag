#version 450
// offset: the normal from an offset map, two lateral displacements in the tangent plane
// (course: "Normal Displacement Storage"; wgsl/surface_maps.wgsl builds the map).
#include "common/bindings.glsl"
#include "common/varyings.glsl"
#include "common/normals.glsl"
#include "common/surface.glsl"

void main() {
    beginSurface();
    vec3 normal = offsetNormal(texCoordOut * material.tiling);
    finishSurface(tangentFrame(), texCoordOut, posWorld, normal, 1.0, 0.0);
}
