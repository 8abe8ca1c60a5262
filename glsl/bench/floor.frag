#version 450
// The benchmark floor: the cheapest fragment shader that writes every target a technique writes.
layout(location = 0) out vec4 fragColor;
#ifndef RELIEF_NO_AUX
layout(location = 1) out vec4 auxHit;
layout(location = 2) out vec4 auxNormal;
#endif

void main() {
    fragColor = vec4(0.5, 0.5, 0.5, 1.0);
#ifndef RELIEF_NO_AUX
    auxHit = vec4(gl_FragCoord.xy, 1.0, 1.0);
    auxNormal = vec4(0.0, 1.0, 0.0, 0.0);
#endif
}
