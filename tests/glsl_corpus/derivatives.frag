// GL's derivatives are taken along its window axes, y up: each channel is 0.5 + 0.25 * 1.
#version 400
out vec4 colour;
void main() {
    vec2 st = gl_FragCoord.xy / 64.0;
    colour = vec4(0.5 + 0.25 * dFdx(gl_FragCoord.x), 0.5 + 0.25 * dFdy(gl_FragCoord.y),
                  0.5 + 16.0 * dFdyFine(st.y) + 0.0 * dFdyCoarse(st).y, 1.0);
}
