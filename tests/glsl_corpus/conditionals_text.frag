#version 150 compatibility
// Macros in #if are their text (1+1*2 is 3), 010 is octal, __LINE__ the directive's line (as #line
// sets it), and a compatibility profile defines GL_compatibility_profile beside GL_core_profile.
#define A 1+1
out vec4 c;
void main() {
#if A*2 == 3 && 010 == 8 && __LINE__ == 7 && defined(GL_compatibility_profile) && defined(GL_core_profile)
#line 100
#if __LINE__ == 100
    c = vec4(0.0, 1.0, 0.0, 1.0);
#else
    c = vec4(1.0, 0.0, 0.0, 1.0);
#endif
#else
    c = vec4(1.0, 0.0, 0.0, 1.0);
#endif
}
