#version 330
// textureSize and texelFetch on a 2-D and a rectangle sampler bound to the same bricks.
uniform sampler2D plain;
uniform sampler2DRect rectangle;
out vec4 result;
void main() {
    ivec2 p = ivec2(gl_FragCoord.xy);
    bool ok = textureSize(plain, 0) == ivec2(256) && textureSize(rectangle) == ivec2(256);
    ok = ok && all(equal(texelFetch(plain, p, 0), texelFetch(rectangle, p)));
    ok = ok && all(equal(texture(rectangle, vec2(p) + 0.5), texelFetch(plain, p, 0)));
    result = ok ? vec4(0.0, 1.0, 0.0, 1.0) : vec4(1.0, 0.0, 0.0, 1.0);
}
