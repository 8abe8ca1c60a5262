#version 450
// The vertex shader of every per-pixel technique: the course's bump-mapping vertex shader.
#include "common/bindings.glsl"
#include "common/varyings.glsl"

layout(location = 0) in vec3 vp;        // position (model)
layout(location = 1) in vec3 norm;      // normal (model)
layout(location = 2) in vec2 texCoord;  // uv
layout(location = 3) in vec4 tangent;   // xyz: dP/du (model), w: handedness

void main() {
    // normal and tangent transformed into world coordinates
    normalOut = (object.normalMatrix * vec4(norm, 0.0)).xyz;
    tangentOut = vec4((object.modelMatrix * vec4(tangent.xyz, 0.0)).xyz, tangent.w);
    posWorld = (object.modelMatrix * vec4(vp, 1.0)).xyz;
    // The slide's lightOut is not passed on: every technique lights its own (displaced) hit point.
    // eye is at the origin in the view coordinates: view vector in world space
    viewOut = (inverse(frame.viewMatrix) * vec4(vec3(0.0), 1.0)).xyz - posWorld;
    texCoordOut = texCoord;
    gl_Position = frame.projectionMatrix * frame.viewMatrix * vec4(posWorld, 1.0);
}
