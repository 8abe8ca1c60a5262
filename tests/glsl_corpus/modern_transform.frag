#version 330 core
uniform sampler2D albedo;
in vec2 uv;
in vec3 n;
out vec4 colour;
void main() {
    colour = texture(albedo, uv) * (0.5 + 0.5 * normalize(n).z);
}
