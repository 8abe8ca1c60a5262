#version 330
flat in int vid;
out vec4 c;
void main() { c = vec4(float(vid) / 255.0, 0.0, 0.0, 1.0); }
