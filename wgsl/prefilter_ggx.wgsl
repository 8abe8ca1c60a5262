// One roughness level of the environment's GGX prefilter: each texel holds the cube's radiance
// convolved with the GGX lobe of roughness r about the texel's direction, with N = V = R (Karis,
// "Real shading in Unreal Engine 4", SIGGRAPH 2013 course), sampled by importance (Hammersley
// points, half vectors from the GGX distribution, Walter et al. 2007) and weighted by N.L. Each
// sample reads the source's box mips at the level whose texels cover the sample's solid angle
// (Krivanek & Colbert, "Real-time shading with filtered importance sampling", EGSR 2008), so a
// few hundred samples give a smooth result. Face texel directions follow
// relief_wgpu/environment.py face_directions, which holds the numpy reference.

struct Params {
    roughness: f32,
    samples: u32,
    source_size: f32,   // the source cube's face size (level 0)
    source_levels: f32,
};

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var source: texture_cube<f32>;
@group(0) @binding(2) var source_sampler: sampler;
@group(0) @binding(3) var level: texture_storage_2d_array<rgba16float, write>;

const PI: f32 = 3.14159265358979;

#include "common/cube.wgsl"

fn radical_inverse(i: u32) -> f32 {
    return f32(reverseBits(i)) * 2.3283064365386963e-10;
}

@compute @workgroup_size(8, 8, 1)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let n = textureDimensions(level).x;
    if (id.x >= n || id.y >= n) {
        return;
    }
    let N = texel_direction(id, n);
    // An orthonormal frame about N.
    let up = select(vec3<f32>(1.0, 0.0, 0.0), vec3<f32>(0.0, 0.0, 1.0), abs(N.z) < 0.999);
    let T = normalize(cross(up, N));
    let B = cross(N, T);
    let alpha = params.roughness * params.roughness;
    let a2 = alpha * alpha;
    let texel_solid_angle = 4.0 * PI / (6.0 * params.source_size * params.source_size);
    var sum = vec3<f32>(0.0);
    var weight = 0.0;
    for (var i = 0u; i < params.samples; i++) {
        let xi = vec2<f32>((f32(i) + 0.5) / f32(params.samples), radical_inverse(i));
        let phi = 2.0 * PI * xi.x;
        let cos_h = sqrt((1.0 - xi.y) / (1.0 + (a2 - 1.0) * xi.y));
        let sin_h = sqrt(max(1.0 - cos_h * cos_h, 0.0));
        let H = T * (sin_h * cos(phi)) + B * (sin_h * sin(phi)) + N * cos_h;
        let L = 2.0 * cos_h * H - N;   // V = N reflected about H
        let n_dot_l = dot(N, L);
        if (n_dot_l <= 0.0) {
            continue;
        }
        // pdf of L = D(h) (n.h) / (4 v.h) = D / 4 with v = n.
        let d = a2 / (PI * pow(cos_h * cos_h * (a2 - 1.0) + 1.0, 2.0));
        let sample_solid_angle = 4.0 / (f32(params.samples) * d);
        let lod = clamp(0.5 * log2(sample_solid_angle / texel_solid_angle) + 1.0, 0.0, params.source_levels - 1.0);
        sum += textureSampleLevel(source, source_sampler, L, lod).rgb * n_dot_l;
        weight += n_dot_l;
    }
    textureStore(level, vec2<i32>(id.xy), i32(id.z), vec4<f32>(sum / max(weight, 1e-6), 1.0));
}
