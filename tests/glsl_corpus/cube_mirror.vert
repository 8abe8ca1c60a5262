#version 150
// A mirror sphere: the reflection vector in world space (GLSL 1.50, in/out without locations).
in vec3 position;
in vec3 normal;
uniform mat4 u_modelViewProjectionMatrix;
uniform vec3 u_camera;
out vec3 reflected;
void main() {
    reflected = reflect(normalize(position - u_camera), normalize(normal));
    gl_Position = u_modelViewProjectionMatrix * vec4(position, 1.0);
}
