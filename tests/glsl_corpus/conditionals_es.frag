#version 300 es
// GLSL ES defines GL_ES; __VERSION__ in the code is the program's (300), not what it compiles as.
precision highp float;
out vec4 c;
void main() {
#ifdef GL_ES
    c = vec4(0.0, 1.0, float(__VERSION__) / 1000.0, 1.0);
#else
    c = vec4(1.0, 0.0, float(__VERSION__) / 1000.0, 1.0);
#endif
}
