#version 330
// Non-square matrices as uniforms and locals: mat2x3, mat3x4, mat4x3.
uniform mat2x3 two_by_three;
uniform mat4x3 four_by_three;
out vec4 result;
void main() {
    mat3x4 m = mat3x4(1.0);
    vec4 v = m * vec3(1.0, 2.0, 3.0);
    vec3 w = two_by_three * vec2(1.0, 1.0);
    vec3 u = four_by_three * vec4(0.0, 0.0, 0.0, 1.0);
    bool ok = v == vec4(1.0, 2.0, 3.0, 0.0) && all(lessThan(abs(w - vec3(5.0, 7.0, 9.0)), vec3(1e-5)));
    ok = ok && all(lessThan(abs(u - vec3(10.0, 11.0, 12.0)), vec3(1e-5)));
    result = ok ? vec4(0.0, 1.0, 0.0, 1.0) : vec4(1.0, 0.0, 0.0, 1.0);
}
