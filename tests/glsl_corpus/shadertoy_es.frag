// Shadertoy compiles GLSL ES 3.00: without a #version, GL_ES is defined and __VERSION__ is 300.
void mainImage(out vec4 o, in vec2 f) {
#if defined(GL_ES) && __VERSION__ == 300
    o = vec4(0.0, 1.0, 0.0, 1.0);
#else
    o = vec4(1.0, 0.0, 0.0, 1.0);
#endif
}
