#version 330 core
// Course slides "Vertex Shader Implementation" (bump and normal mapping), as written.

layout(location = 0) in vec3 vp;
in vec3 norm;
in vec3 tangent;
in vec2 texCoord;

uniform mat4 projectionMatrix;
uniform mat4 viewMatrix;
uniform mat4 modelMatrix;
uniform vec3 lightPosition;

out vec3 normalOut;
out vec3 tangentOut;
out vec3 lightOut;
out vec3 viewOut;
out vec2 texCoordOut;

void main() {
    // normal and tangent transformed into world
    // coordinates
    normalOut = (modelMatrix * vec4(norm,0.0)).xyz;
    tangentOut = (modelMatrix * vec4(tangent,0.0)).xyz;

    // point position transformed from model to world
    // coordinates
    vec3 posWorld = (modelMatrix * vec4(vp,1.0)).xyz;

    // light vector in the world coordinates
    lightOut = posWorld - lightPosition;

    // eye is at the origin in the view coordinates
    // view vector in the world space
    viewOut = (inverse(viewMatrix) *
               vec4(vec3(0.0),1.0)).xyz - posWorld;

    texCoordOut = texCoord;
    gl_Position = projectionMatrix * viewMatrix * vec4(posWorld, 1.0);
}
