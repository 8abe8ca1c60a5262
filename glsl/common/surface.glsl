// The end of every fragment technique: albedo at the (possibly displaced) texture uv, the
// tangent-space normal projected on (T, B, N) in world space, lighting, and the outputs.
// Light and view vectors start at the hit point, which per-pixel displacement moves.
#include "common/tangent_space.glsl"
#include "common/lighting.glsl"
#include "common/environment.glsl"
#include "common/output.glsl"

// Texture-uv derivatives of the *unperturbed* uv, taken at the top of main() in uniform
// control flow: a displaced uv jumps between neighbouring pixels, and derivatives after a
// search loop or a discard are undefined. Every filtered lookup after beginSurface() uses them.
vec2 uvGradX;
vec2 uvGradY;

void beginSurface() {
    vec2 uv = texCoordOut * material.tiling;
    uvGradX = dFdx(uv);
    uvGradY = dFdy(uv);
}

vec3 albedoAt(vec2 meshUv) {
    return textureGrad(ALBEDO, meshUv * material.tiling, uvGradX, uvGradY).rgb;
}

void finishSurface(TangentFrame f, vec2 meshUv, vec3 hitWorld, vec3 tangentNormal, float visibility, float steps) {
    vec3 bumpNormal = toWorld(f, tangentNormal);
    vec3 color = shade(albedoAt(meshUv), bumpNormal, frame.lightPosition.xyz - hitWorld,
                       frame.eyeWorld.xyz - hitWorld, visibility);
    color = applyEnvironment(color, normalize(hitWorld - frame.eyeWorld.xyz), bumpNormal);
    writeSurface(color, meshUv, hitWorld, bumpNormal, steps);
}
