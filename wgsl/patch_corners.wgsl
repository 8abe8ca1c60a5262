// The patch map: the four heights of each bilinear patch in one texel, so the exact ray x patch
// test (glsl/common/texel_ray.glsl) reads a patch with one fetch instead of four.
//
// Patch p is the cell between texel centres p + 0.5 and p + 1.5; texel q = p + 1 of the
// (W + 1) x (H + 1) output holds (H[p], H[p + (1, 0)], H[p + (0, 1)], H[p + (1, 1)]) for
// p = -1 .. size - 1, the corners wrapped for tiled materials and clamped to the edge otherwise,
// as the sampler reads them. Copied from the height texture itself, so the values are the ones
// every other fetch sees. relief_wgpu/precompute.py holds the numpy reference.

struct Params {
    wrap: u32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var height_map: texture_2d<f32>;
@group(0) @binding(2) var patches: texture_storage_2d<rgba32float, write>;

#include "common/height_at.wgsl"

@compute @workgroup_size(8, 8)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let size = vec2<i32>(textureDimensions(height_map, 0));
    let q = vec2<i32>(id.xy);
    if (q.x > size.x || q.y > size.y) {
        return;
    }
    let p = q - 1;
    textureStore(patches, q, vec4<f32>(
        height_at(p, size),
        height_at(p + vec2<i32>(1, 0), size),
        height_at(p + vec2<i32>(0, 1), size),
        height_at(p + vec2<i32>(1, 1), size),
    ));
}
