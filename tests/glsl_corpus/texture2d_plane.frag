#version 120
uniform sampler2D albedo;
varying vec2 uv;
void main() {
    gl_FragColor = texture2D(albedo, uv);
}
