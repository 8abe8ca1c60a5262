#version 400
// Typed subroutines, chosen from the command line (--subroutine shade=blue).
subroutine vec4 Shade(vec2 p);
subroutine(Shade) vec4 red(vec2 p) { return vec4(1.0, 0.0, 0.0, 1.0); }
subroutine(Shade) vec4 blue(vec2 p) { return vec4(0.0, 0.0, p.x * 0.0 + 1.0, 1.0); }
subroutine uniform Shade shade;
out vec4 result;
void main() {
    result = shade(gl_FragCoord.xy);
}
