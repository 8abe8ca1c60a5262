#version 330 core
// Course slide "Variables" (fragment side): in variables, gl_FragCoord, gl_FragDepth, discard.

in vec3 colourOut;
in float depthOut;

// Window rows counted from the top, as this slide's images were made (GL's default is the bottom).
layout(origin_upper_left) in vec4 gl_FragCoord;

out vec4 frag_colour;

void main() {
    // discard: no output in the frame buffer nor the depth buffer (a checkerboard of holes)
    if (mod(floor(gl_FragCoord.x / 8.0) + floor(gl_FragCoord.y / 8.0), 2.0) == 0.0 && depthOut > 0.3) {
        discard;
    }
    frag_colour = vec4(colourOut, 1.0);
    gl_FragDepth = gl_FragCoord.z;
}
