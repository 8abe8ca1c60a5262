#version 450
// What a deferred pass over the standard grid draws (Technique.deferred): vertices 0-35 are the
// grid's bounding box, x, z in [-0.5, 0.5] and y in [-depthScale, 0], as 12 triangles wound
// outwards, so its front faces cover each pixel the displaced grid can reach once; vertices
// 36-38 are a full-screen triangle, for views where the box is not wholly in front of the eye
// (the renderer picks, box_in_front()).
#include "common/bindings.glsl"

// The box's corners as bits: 1 = +x, 2 = top (y = 0), 4 = +z.
const int BOX[36] = int[36](4, 6, 2, 4, 2, 0, 1, 3, 7, 1, 7, 5, 1, 5, 4, 1, 4, 0,
                            2, 6, 7, 2, 7, 3, 2, 3, 1, 2, 1, 0, 4, 5, 7, 4, 7, 6);

void main() {
    mat4 viewProjection = frame.projectionMatrix * frame.viewMatrix;
    int index = int(gl_VertexIndex);   // naga reads it as unsigned
    if (index < 36) {
        int c = BOX[index];
        vec3 corner = vec3((c & 1) != 0 ? 0.5 : -0.5, (c & 2) != 0 ? 0.0 : -material.depthScale,
                           (c & 4) != 0 ? 0.5 : -0.5);
        gl_Position = viewProjection * (object.modelMatrix * vec4(corner, 1.0));
    } else {
        int k = index - 36;
        gl_Position = vec4(vec2(float((k << 1) & 2), float(k & 2)) * 2.0 - 1.0, 0.0, 1.0);
    }
}
