// The tangent frame in world coordinates. DESIGN §3: B = w * cross(N, T) with the stored
// handedness w (the course's cross(normalOut, tangentOut) is -B on the standard plane).

struct TangentFrame {
    vec3 T;  // tangent, dP/du
    vec3 B;  // binormal, dP/dv
    vec3 N;  // geometric normal
};

TangentFrame tangentFrame() {
    TangentFrame f;
    f.N = normalize(normalOut);
    // Gram-Schmidt: interpolation bends T away from N.
    f.T = normalize(tangentOut.xyz - f.N * dot(f.N, tangentOut.xyz));
    f.B = tangentOut.w * cross(f.N, f.T);
    return f;
}

// Tangent-space normal -> world: the slide's projection on (tangent, binormal, normal).
vec3 toWorld(TangentFrame f, vec3 n) {
    return normalize(n.x * f.T + n.y * f.B + n.z * f.N);
}

// World vector -> tangent space (V·T, V·B, V·N).
vec3 toTangent(TangentFrame f, vec3 v) {
    return vec3(dot(v, f.T), dot(v, f.B), dot(v, f.N));
}
