// What the vertex stage hands the fragment stage, all in world coordinates (course slide
// "Vertex Shader Implementation"). RELIEF_STAGE_VERT is defined by the preprocessor.
#ifdef RELIEF_STAGE_VERT
#define VARYING out
#else
#define VARYING in
#endif
layout(location = 0) VARYING vec3 posWorld;     // surface point
layout(location = 1) VARYING vec3 normalOut;    // geometric normal
layout(location = 2) VARYING vec4 tangentOut;   // xyz: tangent (dP/du), w: handedness
layout(location = 3) VARYING vec2 texCoordOut;  // mesh uv
layout(location = 4) VARYING vec3 viewOut;      // surface -> eye
