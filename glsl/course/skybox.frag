#version 330 core
// Course slide: the skybox fragment shader, a texture lookup through a 3-D vector.

in vec3 texCoordOut;

uniform samplerCube cubeMap;

out vec4 frag_colour;

void main() {
    frag_colour = texture( cubeMap, texCoordOut);
}
