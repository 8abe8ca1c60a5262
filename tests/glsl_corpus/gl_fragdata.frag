// GLSL 1.10: gl_FragData[0], a const array, integer loops, a user function with an out parameter.
const float levels[3] = float[3](0.2, 0.4, 0.6);
void accumulate(in float x, out float sum) { sum = x; }
void main() {
    float total = 0.0;
    for (int i = 0; i < 3; i++) {
        float s;
        accumulate(levels[i], s);
        total += s;
    }
    gl_FragData[0] = vec4(total / 1.2, 0.0, 0.0, 1.0);
}
