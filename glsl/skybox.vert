#version 450
// The skybox: one triangle covering the screen at the far plane, carrying the world-space view
// direction of its corners (the direction is affine in screen space, so it interpolates exactly).
// It replaces the course's cube drawn with the depth test off.
#include "common/bindings.glsl"

layout(location = 0) out vec3 texCoordOut;   // the course's name: the cube lookup direction

void main() {
    vec2 corner = vec2(float((gl_VertexIndex << 1) & 2), float(gl_VertexIndex & 2)) * 2.0 - 1.0;
    // Eye-space direction through this NDC corner, then into world space.
    vec3 eyeDir = vec3(corner.x / frame.projectionMatrix[0][0], corner.y / frame.projectionMatrix[1][1], -1.0);
    texCoordOut = transpose(mat3(frame.viewMatrix)) * eyeDir;
    gl_Position = vec4(corner, 1.0, 1.0);
}
