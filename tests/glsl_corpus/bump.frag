#version 330 core
// The slide's bump normal from three height lookups, diffuse lighting.
in vec3 normalOut;
in vec3 tangentOut;
in vec3 lightOut;
in vec2 texCoordOut;
uniform sampler2D heightMap;
uniform sampler2D planeSurface;
uniform float alpha;
uniform vec2 texel;
out vec4 frag_colour;
void main() {
    float h = texture(heightMap, texCoordOut).r;
    float h1 = texture(heightMap, texCoordOut + texel * vec2(1.0, 0.0)).r;
    float h2 = texture(heightMap, texCoordOut + texel * vec2(0.0, 1.0)).r;
    vec3 normal = normalize(cross(vec3(1.0, 0.0, alpha * (h1 - h)), vec3(0.0, 1.0, alpha * (h2 - h))));
    vec3 binormal = cross(normalOut, tangentOut);
    vec3 N = normalize(normal.x * tangentOut + normal.y * binormal + normal.z * normalOut);
    float diffuse = max(dot(N, normalize(-lightOut)), 0.0);
    frag_colour = vec4(texture(planeSurface, texCoordOut).rgb * (0.1 + diffuse), 1.0);
}
