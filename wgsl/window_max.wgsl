// One level of the window max-mip: per level-k cell c, the largest max-mip value over c and its
// three neighbours toward each quadrant, (+x +y, -x +y, +x -y, -x -y) in (r, g, b, a). A step of
// the safe linear search (glsl/common/search_safe.glsl) travels at most one cell at its level,
// so the 2 x 2 cells it can cross are c and its neighbours toward the ray's direction: one fetch
// bounds the step, where the max-mip took up to four and a loop.
//
// Neighbours are addressed as the tracers address cells: a tiled map's wrap (repeating_cell;
// where none of a non-power-of-two tile's cells lines up, the whole map's maximum bounds it), any
// other map's clamp to its last cell, whose maximum bounds the clamped texels beyond the edge.
// relief_wgpu/precompute.py holds the numpy reference.

struct Params {
    wrap: u32,
    level: u32,
    width: u32,   // the height map's size in texels (the max-mip is padded to a square)
    rows: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var maxmip: texture_2d<f32>;
@group(0) @binding(2) var window: texture_storage_2d<rgba32float, write>;

#include "common/tile.wgsl"

fn cell_max(cell: vec2<i32>, level: i32, size: vec2<i32>, side: i32, top: f32) -> f32 {
    if (params.wrap == 1u) {
        let lookup = repeating_cell(cell, level, size, side);
        if (lookup.x < 0) {
            return top;
        }
        return textureLoad(maxmip, lookup, level).r;
    }
    let last = (size - 1) >> vec2<u32>(u32(level));
    return textureLoad(maxmip, clamp(cell, vec2<i32>(0), last), level).r;
}

@compute @workgroup_size(8, 8)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let cells = vec2<i32>(textureDimensions(window));
    let c = vec2<i32>(id.xy);
    if (c.x >= cells.x || c.y >= cells.y) {
        return;
    }
    let level = i32(params.level);
    let size = vec2<i32>(i32(params.width), i32(params.rows));
    let side = i32(textureDimensions(maxmip, 0).x);
    let top = textureLoad(maxmip, vec2<i32>(0), i32(textureNumLevels(maxmip)) - 1).r;
    let here = cell_max(c, level, size, side, top);
    let east = cell_max(c + vec2<i32>(1, 0), level, size, side, top);
    let west = cell_max(c + vec2<i32>(-1, 0), level, size, side, top);
    let north = cell_max(c + vec2<i32>(0, 1), level, size, side, top);
    let south = cell_max(c + vec2<i32>(0, -1), level, size, side, top);
    textureStore(window, c, vec4<f32>(
        max(max(here, east), max(north, cell_max(c + vec2<i32>(1, 1), level, size, side, top))),
        max(max(here, west), max(north, cell_max(c + vec2<i32>(-1, 1), level, size, side, top))),
        max(max(here, east), max(south, cell_max(c + vec2<i32>(1, -1), level, size, side, top))),
        max(max(here, west), max(south, cell_max(c + vec2<i32>(-1, -1), level, size, side, top))),
    ));
}
