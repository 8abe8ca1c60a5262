#version 450
// texture: plain texture mapping lit with the geometric normal, the survey's baseline.
#include "common/bindings.glsl"
#include "common/varyings.glsl"
#include "common/surface.glsl"

void main() {
    beginSurface();
    finishSurface(tangentFrame(), texCoordOut, posWorld, vec3(0.0, 0.0, 1.0), 1.0, 0.0);
}
