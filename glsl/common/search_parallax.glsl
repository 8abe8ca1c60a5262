// Primary searches of the parallax family: one step (or a few) along the ray, no search.
// Each returns the depth fraction t where it puts the hit, on the ray of relief_ray.glsl.

// Kaneko et al. 2001: the offset d(uv) * V.xy / V.z, i.e. the ray point at the depth read at uv0.
float parallaxKaneko(ReliefRay ray) {
    return surfaceDepth(ray.uv0);
}

// Welsh 2004, offset limiting: d(uv) * V.xy without the 1/V.z, so the offset never exceeds
// the depth scale and grazing views stop swimming.
float parallaxLimited(ReliefRay ray) {
    return surfaceDepth(ray.uv0) * ray.V.z;
}

// Premecz 2006 (in the survey's form): the height field replaced by its tangent plane at the
// current point; one step moves the point along the ray by (D - t) * N.z, which is the step
// uv' = uv - d * N.z * V.xy at t = 0.
float parallaxSlopeStep(ReliefRay ray, float t) {
    vec2 uv = rayUv(ray, t);
    float d = surfaceDepth(uv);
    float nz = mappedNormal(uv * material.tiling).z;
    return clamp(t + (d - t) * nz * ray.V.z, 0.0, 1.0);
}

// Iterative parallax: the slope step repeated `iterations` times.
float parallaxIterative(ReliefRay ray, int iterations) {
    float t = 0.0;
    for (int i = 0; i < iterations; i++) {
        t = parallaxSlopeStep(ray, t);
    }
    return t;
}
