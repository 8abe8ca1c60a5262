// Tangent-space normals of the height field, three ways (course: "Normal Computation").
// All take texture uv (mesh uv * tiling) and return a unit normal in (T, B, N) coordinates.

// Bump mapping, as on the slide: three height lookups, h and its neighbours one texel along u
// and v, and alpha = depth scale in texel units, so that alpha * (h1 - h) = depthScale * dH/du
// and the result agrees with the precomputed normal map. The three taps start half a texel
// before uv, so the differences are centred on the pixel instead of half a texel ahead of it.
// They read level 0: a one-texel difference means nothing on a blurred mip level (and the
// normal map, computed from level 0, has no mips either).
vec3 bumpNormal(vec2 uv) {
    vec2 texel = material.heightSize.zw;
    vec2 alpha = material.depthScale * material.tiling * material.heightSize.xy;
    vec2 base = uv - 0.5 * texel;
    float h = textureLod(HEIGHT, base, 0.0).r;
    float h1 = textureLod(HEIGHT, base + vec2(texel.x, 0.0), 0.0).r;
    float h2 = textureLod(HEIGHT, base + vec2(0.0, texel.y), 0.0).r;
    return normalize(cross(vec3(1.0, 0.0, alpha.x * (h1 - h)), vec3(0.0, 1.0, alpha.y * (h2 - h))));
}

// Normal mapping: the precomputed normal map, [0, 1] decoded to [-1, 1]. Explicit LOD 0: the
// map has a single level, and this is called after search loops.
vec3 mappedNormal(vec2 uv) {
    return normalize(textureLod(NORMALS, uv, 0.0).rgb * 2.0 - 1.0);
}

// Offset mapping: the two lateral displacements of the normal; the normal is the unit vector
// above them.
vec3 offsetNormal(vec2 uv) {
    vec2 d = textureLod(OFFSETS, uv, 0.0).rg * 2.0 - 1.0;
    return vec3(d, sqrt(max(1.0 - dot(d, d), 0.0)));
}
