#version 120
#extension GL_ARB_texture_rectangle : enable
// A rectangle texture addressed in texels by the window position; its size from textureSize.
uniform sampler2DRect picture;
void main() {
    vec2 size = vec2(textureSize(picture));
    vec2 p = gl_FragCoord.xy / vec2(64.0) * size;
    gl_FragColor = texture2DRect(picture, p);
}
