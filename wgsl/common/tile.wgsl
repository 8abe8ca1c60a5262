// Texel addressing shared by the kernels: a tiled (repeating) map wraps, any other clamps to
// its edge, as the material sampler does.
fn tile_texel(p: vec2<i32>, size: vec2<i32>, wrap: bool) -> vec2<i32> {
    if (wrap) {
        return (p % size + size) % size;
    }
    return clamp(p, vec2<i32>(0), size - 1);
}

// Where the max-mip holds level-`level` cell `cell` of a repeating map of `size` texels (cells
// numbered in the unwrapped plane around the tile, the max-mip padded to a power-of-two square of
// `side` texels), or (-1, -1) where no cell of it bounds that region: then the caller bounds it
// by the whole map's maximum. Texels (level 0) wrap exactly; so do the cells of a power-of-two
// square map, which fill its max-mip. Any other map's cells line up with the tile's only over
// the tile itself (a cell that runs past its edge holds padding, 1.0: still a bound).
fn repeating_cell(cell: vec2<i32>, level: i32, size: vec2<i32>, side: i32) -> vec2<i32> {
    if (level == 0) {
        return tile_texel(cell, size, true);
    }
    let level_size = vec2<i32>(side >> u32(level));
    if (all(size == vec2<i32>(side))) {
        return (cell % level_size + level_size) % level_size;
    }
    if (any(cell < vec2<i32>(0)) || any((cell << vec2<u32>(u32(level))) >= size)) {
        return vec2<i32>(-1);
    }
    return cell;
}
