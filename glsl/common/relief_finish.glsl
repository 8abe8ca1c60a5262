// From a depth fraction t on the ray to the fragment: tile discard, the displaced point in
// world space, gl_FragDepth, the normal at the hit, self-shadowing, lighting and the aux outputs.
#include "common/shadow.glsl"

void finishRelief(TangentFrame f, ReliefRay ray, float t) {
    vec2 uv = rayUv(ray, t);
    // On a clamped (non-tiled) plane, a hit outside the tile is no hit: the silhouette.
    if (clampsToTile() && (any(lessThan(uv, vec2(0.0))) || any(greaterThan(uv, vec2(1.0))))) {
        discard;
    }
    vec2 travel = uv - ray.uv0;
    // T, B, N are unit vectors and the search measures in uv units (depthScale among them): the
    // hit is that offset times the world length of a uv unit, on the eye ray whatever that is.
    vec3 hitWorld = posWorld + ray.worldPerUv * (travel.x * f.T + travel.y * f.B - t * material.depthScale * f.N);
    vec4 clip = frame.projectionMatrix * frame.viewMatrix * vec4(hitWorld, 1.0);
    gl_FragDepth = clip.z / clip.w;
    float visibility = selfShadow(f, uv, t, hitWorld);
    finishSurface(f, uv, hitWorld, mappedNormal(uv * material.tiling), visibility, float(reliefFetches));
}
