// Cube-map face texel directions, in the Vulkan (and OpenGL) convention: layer order +x, -x, +y,
// -y, +z, -z, and face coordinates (s, t) in [-1, 1], s to the right, t down the image
// (relief_wgpu/environment.py face_directions is the numpy twin).
fn face_direction(face: u32, s: f32, t: f32) -> vec3<f32> {
    switch face {
        case 0u: { return vec3<f32>(1.0, -t, -s); }
        case 1u: { return vec3<f32>(-1.0, -t, s); }
        case 2u: { return vec3<f32>(s, 1.0, t); }
        case 3u: { return vec3<f32>(s, -1.0, -t); }
        case 4u: { return vec3<f32>(s, -t, 1.0); }
        default: { return vec3<f32>(-s, -t, -1.0); }
    }
}

// The unit direction through the centre of texel id.xy of face id.z of an n x n face.
fn texel_direction(id: vec3<u32>, n: u32) -> vec3<f32> {
    let st = (vec2<f32>(id.xy) + 0.5) / f32(n) * 2.0 - 1.0;
    return normalize(face_direction(id.z, st.x, st.y));
}
