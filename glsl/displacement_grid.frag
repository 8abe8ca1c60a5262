#version 450
// displacement (Szirmay-Kalos & Umenhoffer 2008) on the standard grid, shaded once per pixel
// from a depth buffer (Saito & Takahashi 1990, "Comprehensible rendering of 3-D shapes", the
// G-buffer). The displaced grid is drawn first with no fragment stage, into prepassDepth; this
// pass over the grid's box (grid_screen.vert) turns each pixel's depth back into its surface
// point and shades it as normal.frag shades displacement's fragments. Why: the grid's triangles are a few pixels each, and a CPU rasteriser runs the
// fragment stage on every 4x4 block a triangle touches, about four times the pixels.
// On the grid the point alone gives what the vertex stage would interpolate: uv is the object
// x and z + 0.5 (exact, since both are affine over each flat triangle) and N, T are the plane's.
#include "common/bindings.glsl"

layout(set = 3, binding = 0) uniform texture2D prepassDepth;
// The depth pass projects with near and far fitted to the grid's box, so its depth resolves the
// grid at any distance (the camera's own near plane, 0.01, left 2 texels of uv error at 20 units);
// this is clip -> world of that projection, inverted on the CPU in double precision.
layout(std140, set = 3, binding = 1) uniform Prepass {
    mat4 clipToWorld;
    vec4 toCameraDepth;   // x, y: the camera's depth of a point is x * (this pass's depth) + y
} prepass;

// common/varyings.glsl's values, computed here instead of interpolated.
vec3 posWorld;
vec3 normalOut;
vec4 tangentOut;
vec2 texCoordOut;

#include "common/normals.glsl"
#include "common/surface.glsl"

void main() {
    float depth = texelFetch(prepassDepth, ivec2(gl_FragCoord.xy), 0).r;
    vec2 ndc = vec2(2.0, -2.0) * gl_FragCoord.xy * frame.viewport.zw + vec2(-1.0, 1.0);
    vec4 world = prepass.clipToWorld * vec4(ndc, depth, 1.0);
    posWorld = world.xyz / world.w;
    mat3 worldToObject = transpose(mat3(object.normalMatrix));   // inverse of the model's 3x3
    vec3 origin = object.modelMatrix[3].xyz;
    vec3 point = worldToObject * (posWorld - origin);
    vec3 eye = worldToObject * (frame.eyeWorld.xyz - origin);
    // The albedo's mip level: the displaced uv's, as the triangles would give it (fine on a
    // steep wall), but no coarser than the undisplaced plane's under this pixel, which a per-pixel
    // technique uses: where neighbouring pixels see different triangles, the displaced uv jumps.
    texCoordOut = mix(eye.xz, point.xz, eye.y / (eye.y - point.y)) + 0.5;
    beginSurface();
    float planeLod = albedoLod;
    texCoordOut = point.xz + 0.5;
    beginSurface();
    albedoLod = min(albedoLod, planeLod);
    if (depth >= 1.0) discard;   // no grid under this pixel
    // In the camera's depth, which the target's other objects share: both projections map eye
    // depth z to a + b / z, so one is affine in the other (a mat4 product here cost 6 % a frame).
    gl_FragDepth = prepass.toCameraDepth.x * depth + prepass.toCameraDepth.y;
    // mesh.grid(): N = +y, T = +x with handedness w = -1, transformed as displacement.vert does.
    normalOut = (object.normalMatrix * vec4(0.0, 1.0, 0.0, 0.0)).xyz;
    tangentOut = vec4((object.modelMatrix * vec4(1.0, 0.0, 0.0, 0.0)).xyz, -1.0);
    finishSurface(tangentFrame(), texCoordOut, posWorld, mappedNormal(texCoordOut * material.tiling), 1.0, 0.0);
}
