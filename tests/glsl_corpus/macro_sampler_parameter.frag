// A macro whose parameter is named as a sampler: SAMPLE(other, p) samples `other` (the dialect
// rewrote the body's `tex` into the sampler tex).
uniform sampler2D tex;
uniform sampler2D other;
#define SAMPLE(tex, p) texture2D(tex, p)
void main() {
    gl_FragColor = SAMPLE(other, vec2(0.5));
}
