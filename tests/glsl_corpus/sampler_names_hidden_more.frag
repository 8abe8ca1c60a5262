#version 330
// A sampler's name hidden by a for loop's variable, the second name of a declaration and an array
// parameter in float[2] syntax; __LINE__ in the code is the program's line (here 5).
uniform sampler2D tex;
float first(float[2] tex) { return tex[0] + float(__LINE__) * 0.0 + (__LINE__ == 5 ? 0.0 : 1.0); }
out vec4 c;
void main() {
    float acc = 0.0;
    for (int tex = 0; tex < 2; tex++) { acc += 0.25; }
    float a = 0.1, tex = 0.5;
    c = vec4(acc, tex, first(float[2](0.75, 0.0)), 1.0);
}
