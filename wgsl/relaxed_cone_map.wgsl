// Relaxed cone map (Policarpo & Oliveira, "Relaxed cone stepping for relief mapping", GPU Gems 3
// ch. 18, 2007). A relaxed cone may contain surface, but a viewing ray that enters it crosses the
// surface at most once inside it, so a cone step may overshoot one crossing and a binary search
// finds it. Following the original construction, the cone of texel p (apex at p's surface point,
// depth D_p = 1 - H(p)) must exclude every point where a ray from the top of p's column (p, 0)
// leaves the surface after having entered it, if that exit point lies above the apex.
//
// Exit points are found per direction: along each of `directions` lines from p, the surface
// depth profile d(r) is sampled every half texel; the ray from (p, 0) through the profile point
// (r, d(r)) has slope d/r, and it exits there when the surface falls away faster than the ray
// descends, d'(r) > d/r. Each exit with d < D_p limits the ratio to r / (D_p - d). The scan of a
// direction stops once r / D_p (the best any farther point could give) reaches the current ratio.
// Like the original, the construction samples: Bán et al. (EGSR 2024) show such cones can be
// wrong; the binary refinement absorbs most of it. relief_wgpu/precompute.py holds the numpy
// reference of this same sampled construction. Output: rg = (H, ratio), so that the tracer
// reads the height and the cone in one bilinear fetch, as the original packs them.

struct Params {
    max_ratio: f32,    // cap: uv of cone radius per unit of H
    directions: u32,
    wrap: u32,
    _pad: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var height_map: texture_2d<f32>;
@group(0) @binding(2) var cones: texture_storage_2d<rg32float, write>;
@group(0) @binding(3) var bilinear_sampler: sampler;   // linear; repeat when wrap, else clamp

const PI: f32 = 3.14159265358979;
const STEP: f32 = 0.5;   // profile sample spacing, texels

// Surface depth 1 - H at texel coordinates x, bilinear as the renderer samples it.
fn depth_at(x: vec2<f32>, size: vec2<i32>) -> f32 {
    return 1.0 - textureSampleLevel(height_map, bilinear_sampler, x / vec2<f32>(size), 0.0).r;
}

@compute @workgroup_size(8, 8)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let size = vec2<i32>(textureDimensions(height_map, 0));
    let p = vec2<i32>(id.xy);
    if (p.x >= size.x || p.y >= size.y) {
        return;
    }
    let centre = vec2<f32>(p) + 0.5;
    let h = textureLoad(height_map, p, 0).r;
    let apex = 1.0 - h;
    let texel = 1.0 / f32(max(size.x, size.y));
    var ratio = params.max_ratio;
    for (var j = 0u; j < params.directions; j++) {
        let angle = 2.0 * PI * (f32(j) + 0.5) / f32(params.directions);
        let dir = vec2<f32>(cos(angle), sin(angle));
        // A sliding window of three profile samples gives d(r) and its central difference.
        var behind = depth_at(centre, size);
        var here = depth_at(centre + STEP * dir, size);
        var k = 1;
        loop {
            let r = f32(k) * STEP;
            // Nothing farther can narrow the cone below `ratio`, nor can it leave a clamped map.
            if (r * texel >= ratio * apex) {
                break;
            }
            let x = centre + r * dir;
            if (params.wrap == 0u && (any(x < vec2<f32>(0.0)) || any(x > vec2<f32>(size)))) {
                break;
            }
            let ahead = depth_at(x + STEP * dir, size);
            if (here < apex && (ahead - behind) / (2.0 * STEP) > here / r) {
                ratio = min(ratio, r * texel / (apex - here));
            }
            behind = here;
            here = ahead;
            k += 1;
        }
    }
    textureStore(cones, p, vec4<f32>(h, ratio, 0.0, 0.0));
}
