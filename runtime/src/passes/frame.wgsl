// Per-frame values shared by every pass (see `FrameUniform` in passes/mod.rs).
struct Frame {
    view: mat4x4<f32>,
    projection: mat4x4<f32>,
    // width, height, 1 / width, 1 / height (pixels)
    viewport: vec4<f32>,
    // towards the light in view space; w = ambient
    light: vec4<f32>,
    // stroke scale (px per TAM tile), paper strength, contrast exponent, paper scale (px per tile)
    stroke: vec4<f32>,
    // TAM layer count, unused, TAM mip level for the stroke scale, unused
    tam: vec4<f32>,
    // contour width (px), depth threshold (relative), normal threshold, contour darkness
    contour: vec4<f32>,
    // near and far clip distances, contour wobble amplitude (px), unused (the wobble's
    // wavelength is in the composite's table)
    clip: vec4<f32>,
    // occlusion radius (view units), strength, what the composite shows (0 final, 1 contours,
    // 2 strokes, 3 occlusion, 4 tone), 1 for Crytek's sphere kernel
    ao: vec4<f32>,
    // mean brightness of each TAM layer, lightest first, four per vec4
    tones: array<vec4<f32>, 4>,
}

@group(0) @binding(0) var<uniform> frame: Frame;

// A triangle that covers the screen, for the screen-space passes.
@vertex
fn vs_fullscreen(@builtin(vertex_index) index: u32) -> @builtin(position) vec4<f32> {
    let corner = vec2<f32>(f32((index << 1u) & 2u), f32(index & 2u));
    return vec4<f32>(corner * 2.0 - 1.0, 0.0, 1.0);
}

// The same triangle at the far plane: with the depth test "greater" against the G-buffer's
// depth it covers exactly the pixels where a surface was drawn.
@vertex
fn vs_fullscreen_far(@builtin(vertex_index) index: u32) -> @builtin(position) vec4<f32> {
    let corner = vec2<f32>(f32((index << 1u) & 2u), f32(index & 2u));
    return vec4<f32>(corner * 2.0 - 1.0, 1.0, 1.0);
}

// Linear (view-space) depth of a depth-buffer value (perspective, wgpu's 0..1 range).
fn linear_depth(d: f32) -> f32 {
    let near = frame.clip.x;
    let far = frame.clip.y;
    return near * far / (far - d * (far - near));
}

// View-space position at window coordinates `window` (pixels) and depth-buffer value d.
fn view_position_at(window: vec2<f32>, d: f32) -> vec3<f32> {
    let linear = linear_depth(d);
    let ndc = vec2<f32>(window.x * frame.viewport.z * 2.0 - 1.0, 1.0 - window.y * frame.viewport.w * 2.0);
    return vec3<f32>(ndc.x * linear / frame.projection[0][0], ndc.y * linear / frame.projection[1][1], -linear);
}

// An integer hash (PCG's output permutation).
fn hash(x: u32) -> u32 {
    var h = x * 747796405u + 2891336453u;
    h = ((h >> ((h >> 28u) + 4u)) ^ h) * 277803737u;
    return (h >> 22u) ^ h;
}
