#version 120
// texture2DProj with vec3 and vec4 coordinates equals texture2D at the divided point.
uniform sampler2D albedo;
varying vec2 v_texcoord;
void main() {
    vec4 a = texture2DProj(albedo, vec3(v_texcoord * 2.0, 2.0));
    vec4 b = texture2DProj(albedo, vec4(v_texcoord * 4.0, 0.7, 4.0));
    vec4 c = texture2D(albedo, v_texcoord);
    bool ok = all(lessThan(abs(a - c), vec4(1e-5))) && all(lessThan(abs(b - c), vec4(1e-5)));
    gl_FragColor = ok ? vec4(0.0, 1.0, 0.0, 1.0) : vec4(1.0, 0.0, 0.0, 1.0);
}
