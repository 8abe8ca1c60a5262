// Shadertoy style: mainImage, iResolution, fragCoord from the lower-left corner.
uniform vec3 iResolution;
void mainImage(out vec4 fragColor, in vec2 fragCoord) {
    vec2 uv = fragCoord / iResolution.xy;
    fragColor = vec4(uv, 0.0, 1.0);
}
