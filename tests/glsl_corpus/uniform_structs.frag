#version 330
// A uniform struct and an array of structs, given from a table and by member path.
struct Light {
    vec3 position;
    float intensity;
};
uniform Light key;
uniform Light fills[2];
out vec4 result;
bool near(float x, float y) { return abs(x - y) < 1e-5; }
void main() {
    bool ok = near(key.position.y, 2.0) && near(key.intensity, 0.5);
    ok = ok && near(fills[0].intensity, 0.25) && near(fills[1].position.z, -1.0) && near(fills[1].intensity, 0.75);
    result = ok ? vec4(0.0, 1.0, 0.0, 1.0) : vec4(1.0, 0.0, 0.0, 1.0);
}
