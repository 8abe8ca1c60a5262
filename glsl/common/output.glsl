// The fragment outputs every technique writes: colour and, unless RELIEF_NO_AUX is defined (a
// pipeline for frames that need no aux buffers), the two aux targets of DESIGN §3.
layout(location = 0) out vec4 fragColor;   // linear rgb, stored as sRGB
#ifndef RELIEF_NO_AUX
layout(location = 1) out vec4 auxHit;      // hit uv (mesh units), eye distance, 1 = hit
layout(location = 2) out vec4 auxNormal;   // world shading normal, step count
#endif

void writeSurface(vec3 color, vec2 uv, vec3 hitWorld, vec3 normalWorld, float steps) {
    fragColor = vec4(color, 1.0);
#ifndef RELIEF_NO_AUX
    auxHit = vec4(uv, distance(hitWorld, frame.eyeWorld.xyz), 1.0);
    auxNormal = vec4(normalWorld, steps);
#endif
}
