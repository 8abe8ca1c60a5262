// Relaxed cone stepping (Policarpo & Oliveira, GPU Gems 3 ch. 18, 2007): cone steps with the
// relaxed cones of wgsl/relaxed_cone_map.wgsl, which may carry the ray through the surface once.
// The search stops at the first point on or below the surface and returns the bracket made by
// the last step, for a binary refinement (refine.glsl) to close. Height and cone ratio come in
// one bilinear fetch, as in the original.

Bracket relaxedConeSearch(ReliefRay ray, int steps) {
    float travel = length(ray.delta * material.tiling);  // uv per unit t
    float t = 0.0;
    float previous = 0.0;
    for (int i = 0; i < steps; i++) {
        reliefFetches += 1;
        vec2 cone = textureLod(RELAXED_CONES, rayUv(ray, t) * material.tiling, 0.0).rg;  // H, ratio
        float gap = (1.0 - cone.x) - t;  // depth below the ray: -rayGap
        if (gap <= 0.0) {
            break;
        }
        previous = t;
        t = min(t + cone.y * gap / (cone.y + travel), 1.0);
    }
    return Bracket(previous, t, 0.0, 0.0);  // binaryRefine needs no gaps
}
