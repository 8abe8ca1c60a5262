// Self-shadowing: a second march from the hit point toward the light through the slab.
// Hard: any sample of the surface above the light ray shadows. Soft: Tatarchuk's approximate
// soft shadows (I3D 2006), the deepest occluder weighted by how close it is to the hit point.

// Occluder depth in slab units that makes a soft shadow fully dark; chosen by eye on the bricks
// and rivets patterns, where it gives penumbras a few texels wide.
const float SOFT_SHADOW_SHARPNESS = 8.0;
// The refined hit lies a hair below the surface, and a surface sloping up toward the light
// crosses a coarse light ray between samples: without a margin (in slab units) both read as
// occluders and stripe lit slopes with "shadow acne".
const float SHADOW_BIAS = 0.03;

// Samples of the light ray at grazing and at normal incidence: the search's steps, unless the
// technique's steps are not samples (linear_safe's bound whole windows, and would miss walls).
// An exact tracer (one with the patch map) includes refine_exact.glsl, which defines SHADOW_EXACT:
// its hard shadows trace the light ray patch by patch, as its search traces the eye ray; sampled,
// they missed walls thinner than the samples' spacing (2 texels at 32 samples over 64).

#ifndef SHADOW_MAX_STEPS
#define SHADOW_MAX_STEPS material.maxSteps
#define SHADOW_MIN_STEPS material.minSteps
#endif

// The mode: the pipeline constant RELIEF_SHADOWS, which the renderer always gives (an untaken
// uniform branch costs on lavapipe: 6-16 % of the parallax family's frames), else the Material
// block's field.
#ifndef RELIEF_SHADOWS
#define RELIEF_SHADOWS material.shadowMode
#endif

float selfShadow(TangentFrame f, vec2 hitUv, float hitT, vec3 hitWorld) {
    if (RELIEF_SHADOWS == 0) {
        return 1.0;
    }
    vec3 L = normalize(toTangent(f, frame.lightPosition.xyz - hitWorld));
    if (L.z <= 0.0) {
        return 0.0;  // the light is below the polygon
    }
    // Moving up by one slab depth moves uv by L.xy / L.z * depthScale.
    vec2 upDelta = L.xy / max(L.z, 1e-3) * material.depthScale;
#ifdef SHADOW_EXACT
    if (RELIEF_SHADOWS == 1) {
        // What the march tests (the surface more than SHADOW_BIAS above the light ray anywhere) is
        // whether the light ray raised by the bias meets the surface: traced down from where that
        // ray enters the slab to above the hit.
        float top = hitT - SHADOW_BIAS;
        ReliefRay light = ReliefRay(hitUv + upDelta * top, -upDelta, L, 0.0);
        float reached;   // a light ray too long for the walk's bound is lit beyond it
        return walkSpan(texelRay(light), 0.0, top, false, reached) >= 0.0 ? 0.0 : 1.0;
    }
#endif
    int steps = int(round(mix(float(SHADOW_MAX_STEPS), float(SHADOW_MIN_STEPS), L.z)));
    float occlusion = 0.0;
    for (int i = 1; i <= steps; i++) {
        float fraction = float(i) / float(steps);
        float t = hitT * (1.0 - fraction);           // depth of the light ray here
        float above = t - surfaceDepth(hitUv + upDelta * (hitT - t));  // > 0: surface above the ray
        if (above > SHADOW_BIAS) {
            if (RELIEF_SHADOWS == 1) {
                return 0.0;
            }
            occlusion = max(occlusion, above * (1.0 - fraction) * SOFT_SHADOW_SHARPNESS);
        }
    }
    return 1.0 - clamp(occlusion, 0.0, 1.0);
}
