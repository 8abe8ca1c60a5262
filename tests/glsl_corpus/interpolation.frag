#version 330
flat in vec3 faceColour;
smooth in vec3 smoothColour;
noperspective in float screenRamp;
centroid in vec2 centroidUv;
uniform bool showFlat = true;
out vec4 result;
void main() {
    vec3 c = showFlat ? faceColour : smoothColour;
    result = vec4(c + 0.0 * screenRamp + 0.0 * centroidUv.x, 1.0);
}
