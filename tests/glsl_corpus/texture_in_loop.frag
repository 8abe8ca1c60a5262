#version 330
// texture() in non-uniform control flow (a loop left on what it reads), as parallax-occlusion
// shaders do: WGSL's derivative-uniformity rule refuses it unless the page switches it off.
uniform sampler2D albedo;
out vec4 colour;

void main() {
    vec2 uv = gl_FragCoord.xy / 128.0;
    vec4 c = vec4(0.0);
    for (int i = 0; i < 8; i++) {
        c = texture(albedo, uv + vec2(0.02 * float(i), 0.0));
        if (c.r > 0.6) {
            break;
        }
    }
    colour = c;
}
