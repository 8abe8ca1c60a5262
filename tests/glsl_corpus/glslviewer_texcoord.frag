#ifdef GL_ES
precision mediump float;
#endif
// glslViewer style: v_texcoord from the default vertex stage, u_resolution, u_time.
uniform vec2 u_resolution;
uniform float u_time;
varying vec2 v_texcoord;
void main() {
    vec2 st = gl_FragCoord.xy / u_resolution;
    gl_FragColor = vec4(v_texcoord.x, st.y, u_time / 10.0, 1.0);
}
