// A sampler's name, hidden by a struct member, a parameter and a block's local of that name, as
// GLSL's scopes have it (the dialect rewrote every one into the sampler).
uniform sampler2D tex;
struct S { float tex; };
float twice(float tex) { return tex * 2.0; }
void main() {
    S s;
    s.tex = 0.25;
    vec4 c = texture2D(tex, vec2(0.5));
    {
        float tex = 0.5;
        c.b = tex;
    }
    gl_FragColor = vec4(s.tex, twice(0.25), c.b, c.a);
}
