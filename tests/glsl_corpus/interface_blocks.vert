#version 330 core
// LearnOpenGL style: a uniform block of matrices and an interface block of varyings.
layout (location = 0) in vec3 aPos;
layout (location = 1) in vec3 aNormal;
layout (location = 2) in vec2 aTexCoords;
layout (std140) uniform Matrices {
    mat4 projectionMatrix;
    mat4 viewMatrix;
};
uniform Object {
    mat4 modelMatrix;
    float lift;
} object;
out VS_OUT {
    vec3 FragPos;
    vec3 Normal;
    vec2 TexCoords;
} vs_out;
void main() {
    vs_out.FragPos = vec3(object.modelMatrix * vec4(aPos, 1.0));
    vs_out.Normal = aNormal;
    vs_out.TexCoords = aTexCoords;
    gl_Position = projectionMatrix * viewMatrix * vec4(vs_out.FragPos + aNormal * object.lift, 1.0);
}
