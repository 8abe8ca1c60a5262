#version 330
// A uniform struct whose first member is a struct: a table's keys are the outer struct's members.
struct Inner { vec4 k; };
struct Outer { Inner a; float k; };
uniform Outer o;
out vec4 result;
void main() {
    bool ok = abs(o.a.k.x - 0.25) < 1e-6 && abs(o.k - 0.5) < 1e-6;
    result = ok ? vec4(0.0, 1.0, 0.0, 1.0) : vec4(1.0, 0.0, 0.0, 1.0);
}
