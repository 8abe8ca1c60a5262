// The end of every fragment technique: albedo at the (possibly displaced) texture uv, the
// tangent-space normal projected on (T, B, N) in world space, lighting, and the outputs.
// Light and view vectors start at the hit point, which per-pixel displacement moves.
#include "common/tangent_space.glsl"
#include "common/lighting.glsl"
#include "common/output.glsl"

void finishSurface(TangentFrame f, vec2 meshUv, vec3 hitWorld, vec3 tangentNormal, float steps) {
    vec3 albedo = texture(ALBEDO, meshUv * material.tiling).rgb;
    vec3 bumpNormal = toWorld(f, tangentNormal);
    vec3 color = shade(albedo, bumpNormal, frame.lightPosition.xyz - hitWorld, frame.eyeWorld.xyz - hitWorld);
    writeSurface(color, meshUv, hitWorld, bumpNormal, steps);
}
