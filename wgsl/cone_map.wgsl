// Conservative cone map (cone step mapping, Dummer 2006), made safe for the bilinear height
// field as Bán et al. (EGSR 2024) require, by working on texel footprints instead of texel
// centres. With M_j the exact maximum of the surface over footprint j (footprint_max.wgsl):
//   apex A_i = max of M over the 3x3 footprints around i (Bán et al.'s 3x3 filter: the
//              neighbours touch footprint i, so a cone below their top would be empty-sized);
//   ratio c_i = min over footprints j at Chebyshev distance >= 2 with M_j > A_i of
//              gap(i, j) / (M_j - A_i)   (uv units of radius per unit of H),
// gap = the smallest uv distance between the two footprints. A cone of ratio c_i with its apex
// at height A_i anywhere in footprint i then holds no point of the surface.
//
// The search is the max-mip-bounded ring search of Valasek & Bán (EG 2022), simplified: level 0
// is scanned texel by texel within a Chebyshev radius of 7; beyond that each level k scans the
// ring of level-k cells at Chebyshev distance 4..7 around the texel's own cell, taking each
// cell's maximum at the cell's nearest point. Larger cells only lower c, so the map stays
// conservative; the scan stops once no farther cell can lower c. Θ(N² log N) work.
// Output: rgb = (c_i, A_i, M_i). relief_wgpu/precompute.py holds the brute-force numpy reference.

struct Params {
    max_ratio: f32,   // cap on c: the cone of a texel with nothing above it
    levels: u32,      // levels in the max-mip
    wrap: u32,        // 1: the height field repeats
    _pad: u32,
}

#include "common/tile.wgsl"

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var maxmip: texture_2d<f32>;
@group(0) @binding(2) var cones: texture_storage_2d<rgba32float, write>;

// Smallest uv distance between texel footprint p and the block of texels [lo, hi] (inclusive).
fn gap_uv(p: vec2<i32>, lo: vec2<i32>, hi: vec2<i32>, texel: vec2<f32>) -> f32 {
    let d = max(max(lo - p - 1, p - hi - 1), vec2<i32>(0));
    return length(vec2<f32>(d) * texel);
}

@compute @workgroup_size(8, 8)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let size = vec2<i32>(textureDimensions(cones));
    let p = vec2<i32>(id.xy);
    if (p.x >= size.x || p.y >= size.y) {
        return;
    }
    let texel = 1.0 / vec2<f32>(size);
    let own = textureLoad(maxmip, p, 0).r;
    var apex = own;
    for (var dy = -1; dy <= 1; dy++) {
        for (var dx = -1; dx <= 1; dx++) {
            let q = tile_texel(p + vec2<i32>(dx, dy), size, params.wrap == 1u);
            apex = max(apex, textureLoad(maxmip, q, 0).r);
        }
    }
    let top = textureLoad(maxmip, vec2<i32>(0), i32(params.levels) - 1).r;
    let side = i32(textureDimensions(maxmip, 0).x);
    var ratio = params.max_ratio;
    for (var level = 0; level < i32(params.levels); level++) {
        let cell_size = 1 << u32(level);
        let level_size = vec2<i32>(textureDimensions(maxmip, level));
        let centre = p >> vec2<u32>(u32(level));
        let inner = select(4, 2, level == 0);
        // Cells nearer than `inner` were covered by finer levels. The nearest cell of this
        // ring is at least (inner - 1) cells away: stop if even the global maximum there
        // could not narrow the cone.
        let nearest = f32((inner - 1) * cell_size) * min(texel.x, texel.y);
        if (top <= apex || nearest >= ratio * (top - apex)) {
            break;
        }
        for (var dy = -7; dy <= 7; dy++) {
            for (var dx = -7; dx <= 7; dx++) {
                if (max(abs(dx), abs(dy)) < inner) {
                    continue;
                }
                var cell = centre + vec2<i32>(dx, dy);
                var lookup = cell;
                if (params.wrap == 1u) {
                    lookup = repeating_cell(cell, level, size, side);
                } else if (any(cell < vec2<i32>(0)) || any(cell >= level_size)) {
                    continue;
                }
                let m = select(textureLoad(maxmip, lookup, level).r, top, lookup.x < 0);
                if (m > apex) {
                    let lo = cell * cell_size;
                    let gap = gap_uv(p, lo, lo + cell_size - 1, texel);
                    ratio = min(ratio, gap / (m - apex));
                }
            }
        }
    }
    textureStore(cones, p, vec4<f32>(ratio, apex, own, 0.0));
}
