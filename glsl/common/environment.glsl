// Environment mapping (course: "Environment Map-based Reflection"): the reflected or refracted
// view ray, taken into the cube map's coordinate system with the inverse of its model matrix,
// looks up the cube. Refraction enters the surface once (a thin-shell approximation: the ray is
// not traced out again); fresnel mixes the two by Schlick's approximation (Schlick 1994);
// dispersion refracts red, green and blue with their own indices.
//
// RELIEF_ENV_PARAM is a pipeline constant: 0 when the scene has no environment map (the code is
// compiled out: on lavapipe an untaken branch with cube lookups still doubled a frame's cost),
// else the parameterisation surfaces look up, 1 cube, 2 sphere, 3 cylinder.
#include "common/lighting.glsl"

#ifndef RELIEF_ENV_PARAM
#define RELIEF_ENV_PARAM 0
#endif

const float PI = 3.14159265358979;

// The environment along a world direction, through the cube (param 1), sphere (2) or cylinder
// (3) map: the course's three parameterisations (relief_wgpu/environment.py planar_directions).
// Roughness r in [0, 1] picks the mip level r * (levels - 1): the cube's levels are the GGX
// prefilter of wgsl/prefilter_ggx.wgsl, level k for roughness k / (levels - 1).
vec3 environmentLookup(vec3 directionWorld, int param, float roughness) {
    vec3 d = normalize((frame.environmentInverse * vec4(directionWorld, 0.0)).xyz);
    if (param == 2) {
        float m = 2.0 * sqrt(d.x * d.x + d.y * d.y + (d.z + 1.0) * (d.z + 1.0));
        float lod = roughness * float(textureQueryLevels(ENVIRONMENT_PLANAR) - 1);
        return textureLod(ENVIRONMENT_PLANAR, vec2(d.x / m + 0.5, 0.5 - d.y / m), lod).rgb;
    }
    if (param == 3) {
        vec2 uv = vec2(0.5 + atan(d.x, -d.z) / (2.0 * PI), 0.5 - 0.5 * clamp(d.y / max(length(d.xz), 1e-6), -1.0, 1.0));
        float lod = roughness * float(textureQueryLevels(ENVIRONMENT_PLANAR) - 1);
        return textureLod(ENVIRONMENT_PLANAR, uv, lod).rgb;
    }
    return textureLod(ENVIRONMENT, d, roughness * float(textureQueryLevels(ENVIRONMENT) - 1)).rgb;
}

// The environment as --env-param asks for it, at the scene's --roughness or the surface's,
// whichever is rougher.
vec3 environmentColor(vec3 directionWorld, SurfaceSample s) {
    return environmentLookup(directionWorld, RELIEF_ENV_PARAM, max(frame.environment.z, s.roughness));
}

// Schlick's Fresnel reflectance for the cosine between the view ray and the normal.
float schlick(float cosine, float ior) {
    float f0 = (1.0 - ior) / (1.0 + ior);
    f0 *= f0;
    return f0 + (1.0 - f0) * pow(1.0 - clamp(cosine, 0.0, 1.0), 5.0);
}

// The shaded colour with the environment applied; `I` runs from the eye to the surface. A metal
// (a material's metallic map) mirrors the environment in its own colour, whatever --reflectivity.
vec3 applyEnvironment(vec3 shaded, vec3 I, vec3 N, vec3 albedo, SurfaceSample s) {
#if RELIEF_ENV_PARAM == 0
    return shaded;
#else
    int mode = int(frame.environment.x);
    if (mode == 0) {
        return shaded;
    }
    // A bumped normal near the silhouette can face away from the eye; reflect() and refract()
    // assume it faces the incoming ray.
    N = faceforward(N, I, N);
    vec3 reflected = environmentColor(reflect(I, N), s) * s.occlusion * mix(vec3(1.0), albedo, s.metallic);
    if (mode == 1) {
        return mix(shaded, reflected, mix(frame.environment.y, 1.0, s.metallic));
    }
    float eta = 1.0 / frame.refraction.a;
    vec3 refracted = environmentColor(refract(I, N, eta), s);
    if (mode == 4) {
        refracted = vec3(environmentColor(refract(I, N, 1.0 / frame.refraction.r), s).r,
                         environmentColor(refract(I, N, 1.0 / frame.refraction.g), s).g,
                         environmentColor(refract(I, N, 1.0 / frame.refraction.b), s).b);
    }
    if (mode == 2 || mode == 4) {
        return refracted;
    }
    return mix(refracted, reflected, schlick(dot(-I, N), frame.refraction.a));
#endif
}
