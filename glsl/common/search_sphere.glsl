// Sphere tracing through a 3-D distance map (Donnelly, GPU Gems 2 ch. 8): each step moves the
// ray by the distance the map guarantees free of the solid. The map (wgsl/distance_map.wgsl) is
// a lower bound for every point of its voxel, so no step overshoots. Where the free distance is
// under half a texel the ray is next to a column of the surface: sphere steps would shrink
// toward nothing there (the classic stall of rays grazing a surface), so that footprint is
// tested exactly instead and the ray moves on to its wall.
#include "common/refine_exact.glsl"

float sphereSearch(ReliefRay ray, int budget) {
    TexelRay r = texelRay(ray);
    // Texture-uv length of the ray per unit t: lateral travel and depth (depth scale x tiling).
    float speed = length(vec3(ray.delta * material.tiling, material.depthScale * material.tiling));
    int slices = textureSize(distanceMap, 0).z;
    float texelUv = min(material.heightSize.z, material.heightSize.w);
    float t = 0.0;
    Hold hold = holdNowhere();
    int i = 0;
    while (i < budget && t < 1.0) {
        // Step to the next footprint where the free distance gives out; its exact test stays out
        // of this loop (see search_maxmip.glsl).
        vec2 lo = vec2(0.0);
        float tExit = 0.0;
        bool below = false;
        for (; i < budget && t < 1.0; i++) {
            lo = floor(heldPosition(r, t, hold));
            ivec2 cell = ivec2(lo);
            if (leftTile(cell, r.size)) {
                return OFF_TILE;
            }
            reliefFetches += 1;
            int slice = min(int(t * float(slices)), slices - 1);
            float free = texelFetch(distanceMap, ivec3(tileTexel(cell, r.size), slice), 0).r;
            if (free > 0.5 * texelUv) {
                t += free / speed;
                hold = holdNowhere();
                continue;
            }
            tExit = max(cellExit(r, lo, 1.0), t);
            below = true;
            i++;
            break;
        }
        if (!below) {
            break;
        }
        if (exactFootprint(r, lo, t, tExit, hold)) {
            return t;
        }
    }
    return walkRest(r, t);   // the budget ran out above the surface (long grazing rays, deep relief)
}
