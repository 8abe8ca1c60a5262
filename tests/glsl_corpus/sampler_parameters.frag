#version 330
// Samplers passed to functions, and on through a second function.
uniform sampler2D albedo;
uniform samplerCube sky;
in vec2 v_texcoord;
out vec4 result;
vec4 fetch(sampler2D s, vec2 uv) { return texture(s, uv); }
vec4 fetch_twice(sampler2D s, vec2 uv) { return 0.5 * (fetch(s, uv) + texture(s, uv)); }
vec4 look(samplerCube c, vec3 d) { return texture(c, d); }
void main() {
    vec4 direct = texture(albedo, v_texcoord);
    vec4 through = fetch_twice(albedo, v_texcoord);
    bool ok = all(lessThan(abs(direct - through), vec4(1e-6)));
    ok = ok && all(lessThan(abs(look(sky, vec3(0.0, 1.0, 0.0)) - texture(sky, vec3(0.0, 1.0, 0.0))), vec4(1e-6)));
    result = ok ? vec4(0.0, 1.0, 0.0, 1.0) : vec4(1.0, 0.0, 0.0, 1.0);
}
