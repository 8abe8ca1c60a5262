// Diffuse + Blinn-Phong specular in world space (course slide "Light Computation").
// `visibility` in [0, 1] is the self-shadowing term: it dims what the light adds, not the ambient.

vec3 shade(vec3 albedo, vec3 normal, vec3 toLight, vec3 toEye, float visibility) {
    vec3 L = normalize(toLight);
    vec3 V = normalize(toEye);
    vec3 H = normalize(L + V);
    float diffuse = max(dot(normal, L), 0.0);
    // No highlight on faces turned from the light, even where N.H > 0.
    float highlight = diffuse > 0.0 ? pow(max(dot(normal, H), 0.0), material.specular.a) : 0.0;
    vec3 light = frame.lightColor.rgb * visibility;
    return albedo * (frame.lightColor.a + diffuse * light) + material.specular.rgb * highlight * light;
}
