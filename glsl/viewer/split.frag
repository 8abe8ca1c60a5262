#version 450
// The viewer's split view: technique A left of the divider, technique B right of it, both under
// one camera, and a one-pixel line on the divider.
layout(set = 0, binding = 0) uniform texture2D leftColor;
layout(set = 0, binding = 1) uniform sampler frameSampler;
layout(set = 0, binding = 2) uniform texture2D rightColor;
layout(set = 0, binding = 3) uniform Split {
    vec4 divider;  // x: the divider's column (viewer.divider_column), as a float
};
layout(location = 0) in vec2 uv;
layout(location = 0) out vec4 fragColor;

void main() {
    vec4 left = textureLod(sampler2D(leftColor, frameSampler), uv, 0.0);
    vec4 right = textureLod(sampler2D(rightColor, frameSampler), uv, 0.0);
    int x = int(gl_FragCoord.x), column = int(divider.x);
    fragColor = x == column ? vec4(1.0) : (x < column ? left : right);
}
