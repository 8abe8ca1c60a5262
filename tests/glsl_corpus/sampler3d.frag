#version 330
// A 3-D texture (a .npy volume): the slice at depth `slice`, nearest texel centres.
uniform sampler3D volume;
uniform float slice;
in vec2 v_texcoord;
out vec4 result;
void main() {
    result = vec4(texture(volume, vec3(v_texcoord, slice)).rgb, 1.0);
}
