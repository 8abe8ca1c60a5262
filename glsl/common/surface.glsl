// The end of every fragment technique: albedo at the (possibly displaced) texture uv, the
// tangent-space normal projected on (T, B, N) in world space, lighting, and the outputs.
// Light and view vectors start at the hit point, which per-pixel displacement moves.
#include "common/tangent_space.glsl"
#include "common/lighting.glsl"
#include "common/environment.glsl"
#include "common/output.glsl"

// The albedo's mip level from the derivatives of the *unperturbed* uv, taken at the top of
// main() in uniform control flow: a displaced uv jumps between neighbouring pixels, and
// derivatives after a search loop or a discard are undefined. (An explicit level rather than
// textureGrad: on lavapipe textureGrad doubled the cost of a whole texture-mapped frame.)
// Not clamped at 0 (textureLod does that): a map of another size shifts it first (surfaceAt).
float albedoLod;

void beginSurface() {
    vec2 texels = texCoordOut * material.tiling * vec2(textureSize(ALBEDO, 0));
    vec2 dx = dFdx(texels), dy = dFdy(texels);
    albedoLod = 0.5 * log2(max(dot(dx, dx), dot(dy, dy)));
}

vec3 albedoAt(vec2 meshUv) {
    return textureLod(ALBEDO, meshUv * material.tiling, albedoLod).rgb;
}

void finishSurface(TangentFrame f, vec2 meshUv, vec3 hitWorld, vec3 tangentNormal, float visibility, float steps) {
    vec3 bumpNormal = toWorld(f, tangentNormal);
    SurfaceSample s = surfaceAt(meshUv * material.tiling, albedoLod);
    vec3 albedo = albedoAt(meshUv);
    vec3 color = shade(albedo, bumpNormal, frame.lightPosition.xyz - hitWorld, frame.eyeWorld.xyz - hitWorld,
                       visibility, s);
    color = applyEnvironment(color, normalize(hitWorld - frame.eyeWorld.xyz), bumpNormal, albedo, s);
    writeSurface(color, meshUv, hitWorld, bumpNormal, steps);
}
