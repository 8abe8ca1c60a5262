// texelFetch from textures without a sampler: the tracers' exact maps cannot be filtered.
#extension GL_EXT_samplerless_texture_functions : require

// The one bind-group layout every technique shares (relief_wgpu/material.py builds its
// Python side with the same names). Switching technique swaps the pipeline, never these.

// Group 0, binding 0: per-frame camera and light, world space.
layout(std140, set = 0, binding = 0) uniform Frame {
    mat4 viewMatrix;         // world -> eye
    mat4 projectionMatrix;   // eye -> clip (z in [0, 1])
    vec4 eyeWorld;           // xyz: the eye in world coordinates
    vec4 lightPosition;      // xyz: a point light in world coordinates
    vec4 lightColor;         // rgb: light colour, a: ambient intensity
    vec4 viewport;           // width, height, 1/width, 1/height in pixels
    mat4 environmentInverse; // inverse of the cube map's model matrix (course: inverse(modelCubeMapMatrix))
    vec4 environment;        // x: mode (0 none, 1 reflect, 2 refract, 3 fresnel, 4 dispersion),
                             // y: reflectivity, z: GGX roughness of the lookups (0..1),
                             // w: 0 no environment, 1 cube map, 2 sphere map, 3 cylinder map
                             //    (also the pipeline constant RELIEF_ENV_PARAM)
    vec4 refraction;         // rgb: indices of refraction per channel (dispersion), a: the index
} frame;

// Group 1, binding 0: the material's parameter block.
layout(std140, set = 1, binding = 0) uniform Material {
    vec4 heightSize;         // height map width, height, 1/width, 1/height (texels)
    vec4 specular;           // rgb: specular colour, a: Blinn-Phong exponent
    float depthScale;        // depth of H = 0 below the polygon, in uv units (DESIGN §3)
    float tiling;            // texture repeats per uv unit
    int minSteps;            // linear search steps at normal incidence
    int maxSteps;            // linear search steps at grazing incidence
    int refineSteps;         // binary or secant refinement steps
    int iterations;          // iterative parallax / tracer iteration budget
    int shadowMode;          // 0 none, 1 hard, 2 soft
    int flags;               // bit 0: clamp (discard hits outside the tile); bit 1: maps repeat
    int maxMipLevels;        // levels of maxMipMap
    int pad0;
    int pad1;
    int pad2;
} material;

// Group 1, binding 1: the material sampler (trilinear; repeat when tiled, clamp-to-edge otherwise).
layout(set = 1, binding = 1) uniform sampler materialSampler;
// Group 1, binding 2: albedo (sRGB, decoded to linear on sampling).
layout(set = 1, binding = 2) uniform texture2D albedoMap;
// Group 1, binding 3: height map, H in [0, 1], H = 1 on the polygon.
layout(set = 1, binding = 3) uniform texture2D heightMap;
// Group 1, binding 4: tangent-space normal map, xyz encoded from [-1, 1] to [0, 1].
layout(set = 1, binding = 4) uniform texture2D normalMap;
// Group 1, binding 5: offset map, the normal's two lateral displacements (x, y) in [0, 1].
layout(set = 1, binding = 5) uniform texture2D offsetMap;
// Group 1, binding 6: cone map, per texel footprint (cone ratio, cone apex H, footprint max H)
// (wgsl/cone_map.wgsl); read with texelFetch only.
layout(set = 1, binding = 6) uniform texture2D coneMap;
// Group 1, binding 7: 3-D distance map, a lower bound of the distance to the solid per voxel
// (wgsl/distance_map.wgsl), for sphere tracing; read with texelFetch only.
layout(set = 1, binding = 7) uniform texture3D distanceMap;
// Group 1, binding 8: environment cube map.
layout(set = 1, binding = 8) uniform textureCube environmentMap;
// Group 1, binding 9: max-mip pyramid of the footprint maxima, a power-of-two square
// (wgsl/footprint_max.wgsl, wgsl/maxmip_reduce.wgsl); read with texelFetch only.
layout(set = 1, binding = 9) uniform texture2D maxMipMap;
// Group 1, binding 10: relaxed cone map, (H, cone ratio) per texel (wgsl/relaxed_cone_map.wgsl),
// sampled bilinearly so one fetch gives both.
layout(set = 1, binding = 10) uniform texture2D relaxedConeMap;
// Group 1, binding 11: the environment as a sphere or cylinder map (--env-param).
layout(set = 1, binding = 11) uniform texture2D environmentPlanar;
// Group 1, binding 12: the surface map of a material set: roughness, ambient occlusion and
// metallic in r, g, b (linear), each valid where its MATERIAL_FLAG_ bit is set.
layout(set = 1, binding = 12) uniform texture2D surfaceMap;
// Group 1, binding 13: the patch map, the four heights of each bilinear patch (texel p + 1: the
// patch with lower-left texel centre p, wgsl/patch_corners.wgsl); read with texelFetch only.
layout(set = 1, binding = 13) uniform texture2D patchMap;
// Group 1, binding 14: the window max-mip, the max-mip's levels; per cell the maximum over it
// and its neighbours toward +x+y, -x+y, +x-y, -x-y in r, g, b, a (wgsl/window_max.wgsl); read
// with texelFetch only.
layout(set = 1, binding = 14) uniform texture2D windowMaxMap;

// Group 2, binding 0: the object's transforms.
layout(std140, set = 2, binding = 0) uniform Object {
    mat4 modelMatrix;        // model -> world
    mat4 normalMatrix;       // inverse transpose of the model matrix (upper 3x3 used)
} object;

#define MATERIAL_FLAG_CLAMP 1
#define MATERIAL_FLAG_REPEAT 2
#define MATERIAL_FLAG_ROUGHNESS 4
#define MATERIAL_FLAG_AO 8
#define MATERIAL_FLAG_METALLIC 16

// Whether the maps repeat (a tiled material) and whether a hit off the tile is none (the untiled
// plane): the pipeline constants RELIEF_REPEAT and RELIEF_CLAMP, which the renderer always gives
// (tested in the tracers' loops, even an untaken uniform branch costs on lavapipe: 12 % of
// max-mip's frame), else the Material block's flags.
#ifndef RELIEF_REPEAT
#define RELIEF_REPEAT (material.flags & MATERIAL_FLAG_REPEAT)
#endif
#ifndef RELIEF_CLAMP
#define RELIEF_CLAMP (material.flags & MATERIAL_FLAG_CLAMP)
#endif

bool mapsRepeat() { return RELIEF_REPEAT != 0; }
bool clampsToTile() { return RELIEF_CLAMP != 0; }

// Combined samplers do not exist in WebGPU: build them at the point of use.
#define ALBEDO sampler2D(albedoMap, materialSampler)
#define HEIGHT sampler2D(heightMap, materialSampler)
#define NORMALS sampler2D(normalMap, materialSampler)
#define SURFACE sampler2D(surfaceMap, materialSampler)
#define OFFSETS sampler2D(offsetMap, materialSampler)
#define RELAXED_CONES sampler2D(relaxedConeMap, materialSampler)
#define ENVIRONMENT samplerCube(environmentMap, materialSampler)
#define ENVIRONMENT_PLANAR sampler2D(environmentPlanar, materialSampler)
