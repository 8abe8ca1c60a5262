#version 150
uniform samplerCube environment;
in vec3 reflected;
out vec4 fragColour;
void main() {
    fragColour = textureCube(environment, reflected);
}
