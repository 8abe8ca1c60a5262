// Level 0 of the max-mip: the exact maximum of the bilinear height field over each texel's
// footprint [i, i+1] x [j, j+1] (texel units; texel centres at +0.5, DESIGN §3).
//
// A bilinear surface takes its maximum over a rectangle at the rectangle's corners or where
// the lines through texel centres cross its edges, so the footprint's maximum is the largest of
// nine values: the texel itself, the four edge midpoints (mean of the texel and a 4-neighbour)
// and the four corners (mean of a 2x2 block). Neighbours wrap for tiled materials and are
// clamped to the edge otherwise. The output is padded to a power-of-two square with 1.0
// (the highest possible height), which keeps every coarser level conservative.
// relief_wgpu/precompute.py holds the numpy reference.

struct Params {
    wrap: u32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var height_map: texture_2d<f32>;
@group(0) @binding(2) var footprint: texture_storage_2d<r32float, write>;

#include "common/height_at.wgsl"

@compute @workgroup_size(8, 8)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let padded = vec2<i32>(textureDimensions(footprint));
    let size = vec2<i32>(textureDimensions(height_map, 0));
    let p = vec2<i32>(id.xy);
    if (p.x >= padded.x || p.y >= padded.y) {
        return;
    }
    if (p.x >= size.x || p.y >= size.y) {
        textureStore(footprint, p, vec4<f32>(1.0, 0.0, 0.0, 0.0));
        return;
    }
    let c = height_at(p, size);
    var m = c;
    for (var dy = -1; dy <= 1; dy += 2) {
        for (var dx = -1; dx <= 1; dx += 2) {
            let hx = height_at(p + vec2<i32>(dx, 0), size);
            let hy = height_at(p + vec2<i32>(0, dy), size);
            let hxy = height_at(p + vec2<i32>(dx, dy), size);
            m = max(m, max(0.5 * (c + hx), 0.5 * (c + hy)));
            m = max(m, 0.25 * (c + hx + hy + hxy));
        }
    }
    textureStore(footprint, p, vec4<f32>(m, 0.0, 0.0, 0.0));
}
