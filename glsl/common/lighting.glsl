// Diffuse + Blinn-Phong specular in world space (course slide "Light Computation").
// `visibility` in [0, 1] is the self-shadowing term: it dims what the light adds, not the ambient.

// What a material set's maps say about the surface at a point; the constants of the Material
// block where it has no such map.
struct SurfaceSample {
    float roughness;   // GGX roughness in [0, 1]; < 0: none given, the Blinn-Phong exponent stands
    float occlusion;   // ambient occlusion, 1 = open
    float metallic;    // 0 dielectric, 1 metal
};

// RELIEF_SURFACE_MAPS is a pipeline constant: 1 when the material has any of those maps (the
// flags say which), else 0 and the lookup is compiled out.
#ifndef RELIEF_SURFACE_MAPS
#define RELIEF_SURFACE_MAPS 0
#endif

SurfaceSample surfaceAt(vec2 uv, float lod) {
    SurfaceSample s = SurfaceSample(-1.0, 1.0, 0.0);
#if RELIEF_SURFACE_MAPS
    int flags = material.flags;
    // lod is the albedo's: a surface map of another size is that many levels finer or coarser.
    lod += log2(float(textureSize(surfaceMap, 0).x) / float(textureSize(albedoMap, 0).x));
    vec3 maps = textureLod(SURFACE, uv, lod).rgb;
    if ((flags & MATERIAL_FLAG_ROUGHNESS) != 0) s.roughness = maps.r;
    if ((flags & MATERIAL_FLAG_AO) != 0) s.occlusion = maps.g;
    if ((flags & MATERIAL_FLAG_METALLIC) != 0) s.metallic = maps.b;
#endif
    return s;
}

// The Blinn-Phong exponent of GGX roughness r (alpha = r^2; Walter et al. 2007: n = 2 / alpha^2 - 2).
float phongExponent(float roughness) {
    float alpha = max(roughness * roughness, 0.02);
    return clamp(2.0 / (alpha * alpha) - 2.0, 1.0, 4096.0);
}

vec3 shade(vec3 albedo, vec3 normal, vec3 toLight, vec3 toEye, float visibility, SurfaceSample s) {
    vec3 L = normalize(toLight);
    vec3 V = normalize(toEye);
    vec3 H = normalize(L + V);
    float diffuse = max(dot(normal, L), 0.0);
    float exponent = material.specular.a;
    float strength = 1.0;
    if (s.roughness >= 0.0) {
        // Normalised so that a rough surface spreads the highlight rather than brightening it,
        // relative to the material's own exponent ((n + 8) / 8 pi, Akenine-Moller et al.).
        exponent = phongExponent(s.roughness);
        strength = (exponent + 8.0) / (material.specular.a + 8.0);
    }
    vec3 specular = mix(material.specular.rgb, albedo, s.metallic);
    vec3 base = albedo * (1.0 - s.metallic);
    // No highlight on faces turned from the light, even where N.H > 0.
    float highlight = diffuse > 0.0 ? strength * pow(max(dot(normal, H), 0.0), exponent) : 0.0;
    vec3 light = frame.lightColor.rgb * visibility;
    // The ambient reaches a metal through its specular colour, as its diffuse is gone.
    vec3 ambient = frame.lightColor.a * s.occlusion * (base + s.metallic * specular);
    return ambient + base * diffuse * light + specular * highlight * light;
}
