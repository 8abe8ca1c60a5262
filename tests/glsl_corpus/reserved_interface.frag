#version 120
uniform float sample;
uniform vec3 filter;
varying vec3 output;
void main() { gl_FragColor = vec4(filter * sample + 0.0 * output, 1.0); }
