// GLSL 1.10 (no #version): gl_FragColor, a uniform with an initialiser, a full-screen program.
uniform vec3 colour = vec3(1.0, 0.5, 0.25);
void main() {
    gl_FragColor = vec4(colour, 1.0);
}
