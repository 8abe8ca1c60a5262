#version 330 core
// Course slides "Graphic Pipe-line", "Data Types", "Swizzling", "Variables": the basic pipeline.
// Written as on the slides; relief_wgpu/course.py's dialect pass makes it WebGPU GLSL.

layout(location = 0) in vec3 vp;
// 1st param location in glVertexAttribPointer

uniform mat4 projectionMatrix;
uniform mat4 viewMatrix;
uniform mat4 modelMatrix;

out vec3 colourOut;
out float depthOut;

#define height 1.0

void main() {
    // data types: elementary, vectors, matrices (column major), abbreviated initialization
    float a = 1.0;
    vec3 point = vec3(1.0, 1.0, 4.0);
    mat4 ident = mat4(1.0);
    vec3 null_vec = vec3(0.0);
    vec4 point_hom = vec4(point.xy, 0.0, 1.0);

    // swizzling
    vec4 color = vec4(0.3, 0.5, 0.1, 0.5);
    color.rgb = color.rrr;  // gray level from red
    color = vec4(color.rgb, 1.0);  // opaque color

    // conversion into homogeneous coordinates and back to Cartesian coordinates
    mat4 transf = modelMatrix * ident;
    vec3 transf_point = (transf * vec4(vp, 1.0)).xyz;

    // gl_VertexID (gl_VertexIndex in Vulkan GLSL): a colour per corner of each triangle
    int corner = int(gl_VertexID) % 3;
    colourOut = vec3(corner == 0 ? a : 0.2, corner == 1 ? a : 0.2, corner == 2 ? a : 0.2) + null_vec
                + 0.0 * point_hom.xyz * height + 0.0 * color.rgb;
    depthOut = transf_point.y;
    gl_Position = projectionMatrix * viewMatrix * vec4(transf_point, 1.0);
}
