#version 330 core
// The same as fixed_function.vert with the course's names.
in vec3 vp;
in vec3 norm;
in vec2 texCoord;
uniform mat4 modelViewProjectionMatrix;
uniform mat3 normalMatrix;
out vec2 uv;
out vec3 n;
void main() {
    uv = texCoord;
    n = normalMatrix * norm;
    gl_Position = modelViewProjectionMatrix * vec4(vp, 1.0);
}
