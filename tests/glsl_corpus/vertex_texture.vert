#version 330
// A texture read in the vertex stage: the plane displaced by the height map (textureLod).
in vec3 vp;
in vec3 norm;
in vec2 texCoord;
uniform sampler2D heightMap;
uniform mat4 projectionMatrix;
uniform mat4 viewMatrix;
uniform float lift = 0.3;
out float height;
void main() {
    height = textureLod(heightMap, texCoord, 0.0).r;
    gl_Position = projectionMatrix * viewMatrix * vec4(vp + norm * lift * height, 1.0);
}
