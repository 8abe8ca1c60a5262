#version 450
// texture: plain texture mapping lit with the geometric normal, the survey's baseline.
#include "common/bindings.glsl"
#include "common/varyings.glsl"
#include "common/tangent_space.glsl"
#include "common/lighting.glsl"
#include "common/output.glsl"

void main() {
    vec2 uv = texCoordOut * material.tiling;
    vec3 albedo = texture(ALBEDO, uv).rgb;
    vec3 N = tangentFrame().N;
    writeSurface(shade(albedo, N, lightOut, viewOut), texCoordOut, posWorld, N, 0.0);
}
