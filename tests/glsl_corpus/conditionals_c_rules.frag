#version 130
// #if by C's rules: && and ! give 0 or 1, / truncates toward zero (Python's and/not/// did not).
#define A 2
#if (A && 3) == 1 && !A == 0 && -3 / 2 == -1 && -7 % 2 == -1
#define R 1.0
#else
#define R 0.0
#endif
out vec4 c;
void main() { c = vec4(R, float(__VERSION__) / 1000.0, 0.0, 1.0); }
