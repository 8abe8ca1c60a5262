#version 330
// #include "file", read relative to this program's folder.
#include "shared/palette.glsl"
in vec2 v_texcoord;
out vec3 colour;
void main() {
    colour = palette(v_texcoord.x);
}
