// 3-D distance map for sphere tracing (Donnelly, GPU Gems 2 ch. 8), conservative for the
// bilinear height field: voxel (i, j, k) spans texel footprint (i, j) and slab depths
// [k, k + 1] / slices, and stores a lower bound of the distance from any point of the voxel to
// the solid below the surface. The solid under footprint f lies inside the column box
// f x [1 - M_f, 1] (M_f = the footprint's exact maximum, footprint_max.wgsl), so the distance
// from the voxel box to the nearest column box is such a bound. Distances are Euclidean in
// texture-uv units, depth counted as slab fraction x `scale` (= depth_scale x tiling): the map
// belongs to one depth scale. Columns are scanned as in cone_map.wgsl but with narrower rings
// (the map has slices x more texels than a cone map): texel by texel within a Chebyshev radius
// of RADIUS, then for each coarser max-mip level the ring of cells at Chebyshev distance
// INNER..RADIUS (their maximum, their extent), which only lowers the bound. The slab's floor
// (depth 1) is solid everywhere, which caps it.

const RADIUS: i32 = 3;
const INNER: i32 = 2;   // (RADIUS + 1) / 2: the finer level already covered the cells inside

struct Params {
    scale: f32,     // texture-uv length of one slab depth
    levels: u32,    // levels in the max-mip
    wrap: u32,      // 1: the height field repeats
    _pad: u32,
}

#include "common/tile.wgsl"

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var maxmip: texture_2d<f32>;
@group(0) @binding(2) var distances: texture_storage_3d<r32float, write>;

// Distance from the voxel (footprint p, bottom depth `bottom`) to the column box of the
// max-mip cell `cell` of `level`, or `best` if it is no nearer (or outside a clamped map).
fn column_distance(p: vec2<i32>, bottom: f32, cell: vec2<i32>, level: i32, texel: vec2<f32>, best: f32) -> f32 {
    let level_size = vec2<i32>(textureDimensions(maxmip, level));
    var lookup = cell;
    var lookup_level = level;
    if (params.wrap == 1u) {
        lookup = repeating_cell(cell, level, vec2<i32>(textureDimensions(distances).xy),
                                i32(textureDimensions(maxmip, 0).x));
        if (lookup.x < 0) {   // bounded by the whole map's maximum
            lookup = vec2<i32>(0);
            lookup_level = i32(params.levels) - 1;
        }
    } else if (any(cell < vec2<i32>(0)) || any(cell >= level_size)) {
        return best;
    }
    let cell_size = 1 << u32(level);
    let top = 1.0 - textureLoad(maxmip, lookup, lookup_level).r;   // column top depth
    let lo = cell * cell_size;
    let hi = lo + cell_size - 1;
    let gap_xy = vec2<f32>(max(max(lo - p - 1, p - hi - 1), vec2<i32>(0))) * texel;
    let gap_depth = max(top - bottom, 0.0) * params.scale;
    return min(best, length(vec3<f32>(gap_xy, gap_depth)));
}

@compute @workgroup_size(4, 4, 4)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let dims = vec3<i32>(textureDimensions(distances));
    let p = vec3<i32>(id);
    if (any(p >= dims)) {
        return;
    }
    let texel = 1.0 / vec2<f32>(dims.xy);
    let voxel_bottom = f32(p.z + 1) / f32(dims.z);
    var best = max(1.0 - voxel_bottom, 0.0) * params.scale;   // down to the floor
    let spacing = min(texel.x, texel.y);
    // Level 0 ring by ring: a ring r texels out is at least (r - 1) texels away, so most voxels
    // near the surface stop after a ring or two.
    for (var r = 0; r <= RADIUS; r++) {
        if (f32(max(r - 1, 0)) * spacing >= best) {
            break;
        }
        for (var dy = -r; dy <= r; dy++) {
            for (var dx = -r; dx <= r; dx++) {
                if (max(abs(dx), abs(dy)) == r) {
                    best = column_distance(p.xy, voxel_bottom, p.xy + vec2<i32>(dx, dy), 0, texel, best);
                }
            }
        }
    }
    for (var level = 1; level < i32(params.levels); level++) {
        let cell_size = 1 << u32(level);
        let centre = p.xy >> vec2<u32>(u32(level));
        if (f32((INNER - 1) * cell_size) * spacing >= best) {
            break;
        }
        for (var dy = -RADIUS; dy <= RADIUS; dy++) {
            for (var dx = -RADIUS; dx <= RADIUS; dx++) {
                if (max(abs(dx), abs(dy)) >= INNER) {
                    best = column_distance(p.xy, voxel_bottom, centre + vec2<i32>(dx, dy), level, texel, best);
                }
            }
        }
    }
    textureStore(distances, p, vec4<f32>(best, 0.0, 0.0, 0.0));
}
