// glslViewer style: a uniform declared in both branches of #ifdef GL_ES (desktop GL takes the #else).
#ifdef GL_ES
precision highp float;
uniform highp vec2 u_resolution;
#else
uniform vec2 u_resolution;
#endif
uniform float u_time;
void main() {
    vec2 st = gl_FragCoord.xy/u_resolution.xy;
    gl_FragColor = vec4(st.x, st.y, abs(sin(u_time)), 1.0);
}
