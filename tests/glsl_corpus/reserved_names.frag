#version 120
// Names that later GLSL reserves, used as an old program may: a sampler called `texture`,
// variables called sample, input, filter and output.
uniform sampler2D texture;
varying vec2 v_texcoord;
vec4 filter(vec4 input) { return input; }
void main() {
    vec4 sample = texture2D(texture, v_texcoord);
    vec4 output = filter(sample);
    gl_FragColor = output;
}
