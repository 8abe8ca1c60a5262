// An equirectangular (latitude-longitude) image resampled into the six faces of a cube map.
// Direction d -> u = 0.5 + atan2(d.x, -d.z) / 2pi (u = 0.5 looks down -z), v = acos(d.y) / pi
// (v = 0 is straight up); bilinear, u wrapping around, v clamped at the poles. Face texel
// directions follow the Vulkan cube-map convention (relief_wgpu/environment.py face_directions,
// which also holds the numpy reference).

@group(0) @binding(0) var source: texture_2d<f32>;
@group(0) @binding(1) var faces: texture_storage_2d_array<rgba32float, write>;

const PI: f32 = 3.14159265358979;

#include "common/cube.wgsl"

fn texel(p: vec2<i32>, size: vec2<i32>) -> vec3<f32> {
    let q = vec2<i32>((p.x % size.x + size.x) % size.x, clamp(p.y, 0, size.y - 1));
    return textureLoad(source, q, 0).rgb;
}

@compute @workgroup_size(8, 8, 1)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let n = textureDimensions(faces).x;
    if (id.x >= n || id.y >= n) {
        return;
    }
    let d = texel_direction(id, n);
    let size = vec2<i32>(textureDimensions(source, 0));
    let u = 0.5 + atan2(d.x, -d.z) / (2.0 * PI);
    let v = acos(clamp(d.y, -1.0, 1.0)) / PI;
    let x = u * f32(size.x) - 0.5;
    let y = clamp(v * f32(size.y) - 0.5, 0.0, f32(size.y - 1));
    let i = vec2<i32>(i32(floor(x)), min(i32(floor(y)), size.y - 1));
    let f = vec2<f32>(x - floor(x), y - floor(f32(i.y)));
    let top = mix(texel(i, size), texel(i + vec2<i32>(1, 0), size), f.x);
    let bottom = mix(texel(i + vec2<i32>(0, 1), size), texel(i + vec2<i32>(1, 1), size), f.x);
    textureStore(faces, vec2<i32>(id.xy), i32(id.z), vec4<f32>(mix(top, bottom, f.y), 1.0));
}
