// The height at texel `p` as the material sampler reads it: wrapped for tiled materials, clamped
// to the edge otherwise. For kernels that declare `height_map` and a `params.wrap` (1: tiled).
#include "common/tile.wgsl"

fn height_at(p: vec2<i32>, size: vec2<i32>) -> f32 {
    return textureLoad(height_map, tile_texel(p, size, params.wrap == 1u), 0).r;
}
