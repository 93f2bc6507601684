// Composite (thesis 2.5): the paper albedo everywhere, the strokes on it after the brightness
// operator of 2.4.1 (x^exponent, the square root by default). Contours and occlusion join here.

@group(1) @binding(0) var interior_map: texture_2d<f32>;

@group(2) @binding(0) var tam: texture_2d_array<f32>;
@group(2) @binding(1) var paper_albedo: texture_2d<f32>;
@group(2) @binding(2) var paper_relief: texture_2d<f32>;
@group(2) @binding(3) var repeat_sampler: sampler;

@fragment
fn fs_main(@builtin(position) position: vec4<f32>) -> @location(0) vec4<f32> {
    let interior = textureLoad(interior_map, vec2<i32>(position.xy), 0);
    // The albedo texture is sRGB, so this is linear.
    let paper = textureSampleLevel(paper_albedo, repeat_sampler, position.xy / frame.stroke.w, 0.0).rgb;
    // TAM values are greys as drawn on paper, i.e. display values: they darken the paper in
    // display space. With display ≈ linear^(1/2.2) that is one power in either space.
    var strokes = 1.0;
    if (interior.b > 0.0) {
        strokes = clamp(interior.r, 0.0, 1.0);
    }
    if (frame.tam.y > 0.5) {
        return vec4<f32>(paper * pow(strokes, 2.2 * frame.stroke.z), 1.0);
    }
    return vec4<f32>(pow(paper, vec3<f32>(1.0 / 2.2)) * pow(strokes, frame.stroke.z), 1.0);
}
