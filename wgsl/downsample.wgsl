// One mip level from the level above it, drawn as a full-screen triangle into the level: each
// texel is the mean of the block of texels it covers, ceil(size / next size) a side (the block
// overlaps its neighbour's by one texel on odd sizes; relief_wgpu/textures.py _downsample is
// the numpy reference). textureLoad decodes an sRGB level to linear light and the attachment
// encodes the mean back, so albedo is averaged as light, not as bytes.

@group(0) @binding(0) var finer: texture_2d<f32>;

@vertex
fn vs(@builtin(vertex_index) index: u32) -> @builtin(position) vec4<f32> {
    let corner = vec2<f32>(f32((index << 1u) & 2u), f32(index & 2u));
    return vec4<f32>(corner * 2.0 - 1.0, 0.0, 1.0);
}

@fragment
fn fs(@builtin(position) position: vec4<f32>) -> @location(0) vec4<f32> {
    let size = vec2<i32>(textureDimensions(finer));
    let next = max(size / 2, vec2<i32>(1));
    let texel = vec2<i32>(position.xy);
    let first = texel * size / next;
    let count = (size + next - 1) / next;
    var sum = vec4<f32>(0.0);
    for (var y = 0; y < count.y; y++) {
        for (var x = 0; x < count.x; x++) {
            sum += textureLoad(finer, min(first + vec2<i32>(x, y), size - 1), 0);
        }
    }
    return sum / f32(count.x * count.y);
}
