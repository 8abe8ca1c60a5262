#version 330 core
// Course slides "Fragment Shader Implementation": (2) the bump normal from three height lookups,
// then the displaced normal in world coordinates and diffuse + specular lighting.
// As on the slide, the neighbours are one texture unit away: the program passes them the size
// of one texel through `texel` (the slide's vec2(1.0,0.0) assumes texel units, i.e. a rectangle
// texture), and the binormal is the slide's cross(normalOut, tangentOut).

in vec3 normalOut;
in vec3 tangentOut;
in vec3 lightOut;
in vec3 viewOut;
in vec2 texCoordOut;

uniform sampler2D heightMap;
uniform sampler2D displacementMap;
uniform float alpha;
uniform vec2 texel;

out vec4 frag_colour;

void main() {
    // (2): height map lookup on two neighboring pixels
    float h = texture( heightMap, texCoordOut ).r;
    float h1 = texture( heightMap,
                      texCoordOut + texel * vec2(1.0,0.0) ).r;
    float h2 = texture( heightMap,
                      texCoordOut + texel * vec2(0.0,1.0) ).r;

    // normal calculation from cross product
    // with alpha as height scaling factor
    vec3 normal = normalize(cross(vec3(1.0,0.0,alpha*(h1-h)),
                                  vec3(0.0,1.0,alpha*(h2-h))));

    // binormal is the cross product of tangent
    // and normal
    vec3 binormal = cross( normalOut , tangentOut );

    // bump normal change of coordinate system:
    // from tangent to world coordinates by
    // using the tangent and normal received
    // from the fragment shader in world coordinates
    vec3 bumpNormal = normal.x * tangentOut
                     + normal.y * binormal
                     + normal.z * normalOut;

    // standard diffuse and specular lighting with the displaced normal (slide "Light Computation")
    vec3 N = normalize(bumpNormal);
    vec3 L = normalize(-lightOut);
    vec3 V = normalize(viewOut);
    float diffuse = max(dot(N, L), 0.0);
    float specular = pow(max(dot(reflect(-L, N), V), 0.0), 32.0);
    vec3 base = vec3(0.8, 0.55, 0.4) + 0.0 * texture(displacementMap, texCoordOut).rgb;
    frag_colour = vec4(base * (0.15 + diffuse) + vec3(0.3) * specular, 1.0);
}
