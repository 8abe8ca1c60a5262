#version 120
// Later GLSL's reserved words as the names of a varying and of uniforms (block members).
attribute vec3 position;
varying vec3 output;
void main() { output = position; gl_Position = vec4(position.xz * 2.0, 0.0, 1.0); }
