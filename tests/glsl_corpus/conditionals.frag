#version 330
// Preprocessor conditionals as desktop GL 3.30 takes them: the dialect keeps only the taken branches.
#define QUALITY 2
#if QUALITY > 1 && defined(QUALITY)
  #define STEPS 8
#elif QUALITY == 1
  #define STEPS 4
#else
  #define STEPS 1
#endif
#if __VERSION__ >= 330
out vec4 result;
#define OUT result
#else
#define OUT gl_FragColor
#endif
#ifndef GL_ES
uniform float scale = 0.5;
#endif
#if !defined(NOPE) && (STEPS / 3 == 2)
const float k = 1.0;
#else
const float k = 0.0;
#endif
void main() { OUT = vec4(float(STEPS) / 8.0 * scale, k, 0.0, 1.0); }
