#version 120
// The texture's uv square drawn over the whole image: each pixel centre is a texel centre.
attribute vec3 vp;
attribute vec2 texCoord;
varying vec2 uv;
void main() {
    uv = texCoord;
    gl_Position = vec4(texCoord * 2.0 - 1.0, 0.0, 1.0);
}
