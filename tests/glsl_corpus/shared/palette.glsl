// Included by includes.frag.
vec3 palette(float t) {
    return vec3(t, 1.0 - t, 0.5);
}
