#version 330 core
// Course slide "Implementation of Environment Map-based Reflection": cube map rendering. The
// cube's own vertex coordinates are the texture coordinates.

layout(location = 0) in vec3 vp;

uniform mat4 projectionMatrix;
uniform mat4 viewMatrix;

out vec3 texCoordOut;

void main() {
    texCoordOut = vp;
    // a cube large enough to contain the scene, around the eye (the depth test is off)
    gl_Position = projectionMatrix * mat4(mat3(viewMatrix)) * vec4(vp * 50.0, 1.0);
}
