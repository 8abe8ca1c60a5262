// GLSL 1.10 with the fixed-function built-ins: gl_Vertex, gl_Normal, gl_MultiTexCoord0,
// gl_NormalMatrix and ftransform().
varying vec2 uv;
varying vec3 n;
void main() {
    uv = gl_MultiTexCoord0.st;
    n = gl_NormalMatrix * gl_Normal;
    gl_Position = ftransform();
}
