#version 330 core
out vec4 FragColor;
in VS_OUT {
    vec3 FragPos;
    vec3 Normal;
    vec2 TexCoords;
} fs_in;
uniform sampler2D diffuseTexture;
void main() {
    FragColor = texture(diffuseTexture, fs_in.TexCoords) * (0.5 + 0.5 * fs_in.Normal.y);
}
