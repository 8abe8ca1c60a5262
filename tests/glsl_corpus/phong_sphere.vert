#version 330 core
// Per-pixel Phong: positions and normals in eye space through the well-known matrices.
in vec3 vp;
in vec3 norm;
uniform mat4 projectionMatrix;
uniform mat4 modelViewMatrix;
uniform mat3 normalMatrix;
uniform mat4 viewMatrix;
uniform vec3 lightPosition;
smooth out vec3 eyeNormal;
smooth out vec3 eyePosition;
flat out vec3 eyeLight;
void main() {
    vec4 p = modelViewMatrix * vec4(vp, 1.0);
    eyePosition = p.xyz;
    eyeNormal = normalMatrix * norm;
    eyeLight = (viewMatrix * vec4(lightPosition, 1.0)).xyz;
    gl_Position = projectionMatrix * p;
}
