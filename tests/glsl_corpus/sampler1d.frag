#version 130
// A 1-D texture (a one-row image) looked up along x.
uniform sampler1D ramp;
in vec2 v_texcoord;
out vec4 result;
void main() {
    result = texture1D(ramp, v_texcoord.x);
}
