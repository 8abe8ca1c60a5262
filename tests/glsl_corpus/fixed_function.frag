uniform sampler2D albedo;
varying vec2 uv;
varying vec3 n;
void main() {
    gl_FragColor = texture2D(albedo, uv) * (0.5 + 0.5 * normalize(n).z);
}
