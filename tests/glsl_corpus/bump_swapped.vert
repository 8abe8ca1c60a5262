#version 330 core
// The same, with tangent and texCoord at each other's locations: bound by name, not location.
layout(location = 0) in vec3 vp;
layout(location = 1) in vec3 norm;
layout(location = 3) in vec2 texCoord;
layout(location = 2) in vec3 tangent;
uniform mat4 projectionMatrix;
uniform mat4 viewMatrix;
uniform mat4 modelMatrix;
uniform vec3 lightPosition;
out vec3 normalOut;
out vec3 tangentOut;
out vec3 lightOut;
out vec2 texCoordOut;
void main() {
    normalOut = (modelMatrix * vec4(norm, 0.0)).xyz;
    tangentOut = (modelMatrix * vec4(tangent, 0.0)).xyz;
    vec3 posWorld = (modelMatrix * vec4(vp, 1.0)).xyz;
    lightOut = posWorld - lightPosition;
    texCoordOut = texCoord;
    gl_Position = projectionMatrix * viewMatrix * vec4(posWorld, 1.0);
}
