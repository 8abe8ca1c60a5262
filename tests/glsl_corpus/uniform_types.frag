#version 330
// Every std140 kind of the slides' syntax, several declarators and initialisers on one line:
// green when each value arrived as the test gave it, red otherwise.
uniform vec3 a, b = vec3(0.25, 0.5, 0.75);
uniform float weights[3];
uniform int count;
uniform uint mask;
uniform bool enabled;
uniform bvec2 flags;
uniform ivec2 cell;
uniform mat2 rotation;
uniform mat3 basis;
uniform mat3x2 shear;
uniform mat4 transform;
out vec4 result;
bool near(float x, float y) { return abs(x - y) < 1e-5; }
void main() {
    bool ok = near(a.x, 1.0) && near(a.y, 2.0) && near(a.z, 3.0) && near(b.y, 0.5) && near(b.z, 0.75);
    ok = ok && near(weights[0], 0.5) && near(weights[1], 1.5) && near(weights[2], 2.5);
    ok = ok && count == -3 && mask == 5u && enabled && flags.x && !flags.y && cell == ivec2(7, -2);
    ok = ok && near(rotation[0][0], 1.0) && near(rotation[0][1], 2.0) && near(rotation[1][0], 3.0) && near(rotation[1][1], 4.0);
    ok = ok && near(basis[1][2], 6.0) && near(basis[2][0], 7.0) && near(shear[2][1], 6.0) && near(shear[1][0], 3.0);
    ok = ok && near(transform[3][0], 13.0) && near(transform[0][3], 4.0);
    result = ok ? vec4(0.0, 1.0, 0.0, 1.0) : vec4(1.0, 0.0, 0.0, 1.0);
}
