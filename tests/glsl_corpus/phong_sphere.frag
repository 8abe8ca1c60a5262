#version 330 core
smooth in vec3 eyeNormal;
smooth in vec3 eyePosition;
flat in vec3 eyeLight;
uniform float shininess = 64.0;
out vec4 colour;
void main() {
    vec3 N = normalize(eyeNormal);
    vec3 L = normalize(eyeLight - eyePosition);
    vec3 V = normalize(-eyePosition);
    vec3 R = reflect(-L, N);
    float diffuse = max(dot(N, L), 0.0);
    float specular = pow(max(dot(R, V), 0.0), shininess);
    colour = vec4(vec3(0.2, 0.3, 0.6) * diffuse * 0.5 + vec3(specular), 1.0);
}
