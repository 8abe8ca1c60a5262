// Shadertoy's inputs named only in macros, a common idiom: they are declared too.
#define R iResolution
#define T(p) texture(iChannel0, p)
void mainImage(out vec4 o, in vec2 f) {
    vec2 uv = f / R.xy;
    o = vec4(uv, T(uv).b, 1.0);
}
