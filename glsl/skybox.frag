#version 450
// The skybox (course: "cube map rendering"): the environment seen along the view ray. It writes
// no hit to the aux targets: the background is not a surface.
#include "common/bindings.glsl"
#include "common/environment.glsl"
#include "common/output.glsl"

layout(location = 0) in vec3 texCoordOut;

void main() {
    // Always through the cube: a sphere map is only good for directions toward its viewer, and a
    // cylinder map has no poles; they are for the reflections.
    fragColor = vec4(environmentLookup(normalize(texCoordOut), 1, 0.0), 1.0);
#ifndef RELIEF_NO_AUX
    auxHit = vec4(0.0);
    auxNormal = vec4(0.0);
#endif
}
