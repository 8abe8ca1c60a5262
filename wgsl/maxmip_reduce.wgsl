// One level of the max-mip pyramid (Tevs, Ihrke, Seidel, I3D 2008): each texel is the
// maximum of the 2x2 texels below it, so a texel of level k bounds the height field over the
// 2^k x 2^k texel footprints it covers.

@group(0) @binding(0) var finer: texture_2d<f32>;
@group(0) @binding(1) var coarser: texture_storage_2d<r32float, write>;

@compute @workgroup_size(8, 8)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let size = vec2<i32>(textureDimensions(coarser));
    let p = vec2<i32>(id.xy);
    if (p.x >= size.x || p.y >= size.y) {
        return;
    }
    let q = 2 * p;
    let m = max(
        max(textureLoad(finer, q, 0).r, textureLoad(finer, q + vec2<i32>(1, 0), 0).r),
        max(textureLoad(finer, q + vec2<i32>(0, 1), 0).r, textureLoad(finer, q + vec2<i32>(1, 1), 0).r),
    );
    textureStore(coarser, p, vec4<f32>(m, 0.0, 0.0, 0.0));
}
