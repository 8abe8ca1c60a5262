#version 450
// The viewer's blit: the offscreen frame (possibly rendered smaller while the camera moves)
// scaled to the window.
layout(set = 0, binding = 0) uniform texture2D frameColor;
layout(set = 0, binding = 1) uniform sampler frameSampler;
layout(location = 0) in vec2 uv;
layout(location = 0) out vec4 fragColor;

void main() {
    fragColor = textureLod(sampler2D(frameColor, frameSampler), uv, 0.0);
}
