#version 330 core
// Course slide: the reflection fragment shader. `planeSurface` is declared as on the slide (a
// rectangle texture addressed in texels) and mixed in faintly, so the sampler2DRect rewrite runs.

// reflection vector in cube map coordinates
in vec3 ViewReflectWorld;

// Window rows counted from the top, as this slide's images were made (GL's default is the bottom).
layout(origin_upper_left) in vec4 gl_FragCoord;

// vertex in world coordinates
uniform sampler2DRect planeSurface;

//Cubemap
uniform samplerCube cubemap;

out vec4 frag_colour;

void main() {
    vec4 color
        = texture(cubemap,
                  normalize(ViewReflectWorld));
    frag_colour = mix(color, texture(planeSurface, gl_FragCoord.xy), 0.1);
}
