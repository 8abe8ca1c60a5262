#version 330 core
// Course slide: reflection rendering, the reflection vector computed in the vertex shader in
// the cube map's coordinate system.

layout(location = 0) in vec3 vp;
in vec3 norm;

uniform mat4 projectionMatrix;
uniform mat4 viewMatrix;
uniform mat4 modelMatrix;
uniform mat4 modelCubeMapMatrix;
uniform vec3 eye;

out vec3 ViewReflectWorld;

void main() {
    // vertex in world coordinates
    vec3 vertexWorld = (modelMatrix * vec4(vp,1.0)).xyz;
    vec3 normalWorld = (modelMatrix * vec4(norm,0)).xyz;
    vec3 VertexToEyeWorld = normalize(vertexWorld - eye);

    // local light reflection vector in world coordinates
    ViewReflectWorld =
        normalize(reflect(VertexToEyeWorld, normalWorld));
    // reflection vector in cube map coordinates
    ViewReflectWorld = (inverse(modelCubeMapMatrix)
        * vec4(ViewReflectWorld,0.0)).xyz;

    gl_Position = projectionMatrix * viewMatrix * vec4(vertexWorld, 1.0);
}
