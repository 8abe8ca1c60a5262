#version 330
// flat, smooth, noperspective and centroid varyings side by side.
in vec3 vp;
uniform mat4 modelViewProjectionMatrix;
flat out vec3 faceColour;
smooth out vec3 smoothColour;
noperspective out float screenRamp;
centroid out vec2 centroidUv;
void main() {
    faceColour = vp + 0.5;
    smoothColour = vp + 0.5;
    screenRamp = vp.x + 0.5;
    centroidUv = vp.xy;
    gl_Position = modelViewProjectionMatrix * vec4(vp, 1.0);
}
