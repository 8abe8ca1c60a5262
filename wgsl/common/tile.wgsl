// Texel addressing shared by the kernels: a tiled (repeating) map wraps, any other clamps to
// its edge, as the material sampler does.
fn tile_texel(p: vec2<i32>, size: vec2<i32>, wrap: bool) -> vec2<i32> {
    if (wrap) {
        return (p % size + size) % size;
    }
    return clamp(p, vec2<i32>(0), size - 1);
}
