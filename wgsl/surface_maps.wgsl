// Normal map and offset map from a height field (course: "Normal Displacement Storage").
//
// The relief surface in tangent space is z(u, v) = scale * (H(u, v) - 1), so its normal is
// normalize(-scale * dH/du, -scale * dH/dv, 1), with dH/du by central differences in uv
// units. `scale` is the depth scale in texture-uv units (depth_scale * tiling).
// Storage follows the course: values in [-1, 1] are mapped to [0, 1]; the maps are rgba16float,
// since 8 bits put a 0.3 degree tilt on flat regions (0 encodes as 128/255).
//   normal map: rgb = n * 0.5 + 0.5, a = 1
//   offset map: rg  = n.xy * 0.5 + 0.5 (the two lateral displacements; n.z = sqrt(1 - |n.xy|^2))
// relief_wgpu/precompute.py holds the numpy reference the tests compare against.

struct Params {
    scale: f32,
    wrap: u32,       // 1: the height field repeats (tiled material); 0: clamp to the edge
    _pad0: u32,
    _pad1: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var height_map: texture_2d<f32>;
@group(0) @binding(2) var normal_map: texture_storage_2d<rgba16float, write>;
@group(0) @binding(3) var offset_map: texture_storage_2d<rgba16float, write>;

#include "common/height_at.wgsl"

fn surface_normal(p: vec2<i32>, size: vec2<i32>) -> vec3<f32> {
    let dh_du = (height_at(p + vec2<i32>(1, 0), size) - height_at(p - vec2<i32>(1, 0), size)) * 0.5 * f32(size.x);
    let dh_dv = (height_at(p + vec2<i32>(0, 1), size) - height_at(p - vec2<i32>(0, 1), size)) * 0.5 * f32(size.y);
    return normalize(vec3<f32>(-params.scale * dh_du, -params.scale * dh_dv, 1.0));
}

@compute @workgroup_size(8, 8)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let size = vec2<i32>(textureDimensions(height_map, 0));
    let p = vec2<i32>(id.xy);
    if (p.x >= size.x || p.y >= size.y) {
        return;
    }
    let n = surface_normal(p, size);
    textureStore(normal_map, p, vec4<f32>(n * 0.5 + 0.5, 1.0));
    textureStore(offset_map, p, vec4<f32>(n.xy * 0.5 + 0.5, 0.0, 1.0));
}
