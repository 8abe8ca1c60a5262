#version 330
// A flat varying takes the value of the triangle's last vertex, GL's provoking vertex (WebGPU's
// is the first); gl_VertexID is an int, as in GL.
in vec3 position;
uniform mat4 modelViewProjectionMatrix;
flat out int vid;
void main() { vid = gl_VertexID; gl_Position = modelViewProjectionMatrix * vec4(position, 1.0); }
