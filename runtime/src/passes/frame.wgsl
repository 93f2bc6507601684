// Per-frame values shared by every pass (`FrameUniform` in passes/uniforms.rs, field by field).
struct Frame {
    view: mat4x4<f32>,
    projection: mat4x4<f32>,
    // pixels
    viewport_size: vec2<f32>,
    // 1 / viewport_size
    pixel_size: vec2<f32>,
    // towards the light, view space
    light_direction: vec3<f32>,
    ambient: f32,
    // pixels per TAM tile
    stroke_scale: f32,
    paper_strength: f32,
    contrast_exponent: f32,
    // pixels per paper tile
    paper_scale: f32,
    tam_layers: u32,
    // the TAM's mip level for the stroke scale (below 0 for tiles larger than the TAM)
    tam_mip_level: f32,
    // pixels
    contour_width: f32,
    contour_depth_threshold: f32,
    contour_normal_threshold: f32,
    contour_darkness: f32,
    near: f32,
    far: f32,
    // amplitude in pixels (the wavelength is in the composite's table)
    contour_wobble: f32,
    // view units
    occlusion_radius: f32,
    occlusion_strength: f32,
    // what the composite shows: 0 final, 1 contours, 2 strokes, 3 occlusion, 4 tone
    show: u32,
    // 1 for Crytek's sphere kernel
    sphere_kernel: u32,
    // 0: TAM coordinates on the surface, 1: on the screen (interior.wgsl)
    stroke_space: u32,
    // 1 for an orthographic projection
    orthographic: u32,
    // the eye's distance to its target
    view_distance: f32,
    // lines and contours keep their width up to width_from view distances and ease to
    // width_scale times it at width_to
    width_from: f32,
    width_to: f32,
    width_scale: f32,
    // ColourParams (params.rs): contours' share of the part's colour, the paper's colour (used
    // where paper_colour_set is 1, else the baked albedo) and how its height shades it, the
    // marks' colour without materials. Linear RGB.
    contour_tint: f32,
    paper_colour: vec3<f32>,
    paper_colour_set: u32,
    lead_colour: vec3<f32>,
    paper_grain: f32,
    // target pixels per pixel of the drawing (1 but in measurements; uniforms.rs):
    // stroke_scale and paper_scale are multiplied by it, and the marks' footprint grows by it
    pixel_density: f32,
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

// Linear (view-space) depth of a depth-buffer value (wgpu's 0..1 range).
fn linear_depth(d: f32) -> f32 {
    let near = frame.near;
    let far = frame.far;
    if (frame.orthographic != 0u) {
        return near + d * (far - near);
    }
    return near * far / (far - d * (far - near));
}

// View-space position at window coordinates `window` (pixels) and depth-buffer value d.
fn view_position_at(window: vec2<f32>, d: f32) -> vec3<f32> {
    let linear = linear_depth(d);
    let ndc = vec2<f32>(window.x * frame.pixel_size.x * 2.0 - 1.0, 1.0 - window.y * frame.pixel_size.y * 2.0);
    // The rays spread with the depth in perspective, run parallel in an orthographic view.
    let spread = select(linear, 1.0, frame.orthographic != 0u);
    return vec3<f32>(ndc.x * spread / frame.projection[0][0], ndc.y * spread / frame.projection[1][1], -linear);
}

// View units a pixel spans (vertically) at view depth `depth`.
fn pixel_span(depth: f32) -> f32 {
    let at_unit_depth = 2.0 / (frame.projection[1][1] * frame.viewport_size.y);
    return select(depth * at_unit_depth, at_unit_depth, frame.orthographic != 0u);
}

// The direction from the eye towards view-space point p: p itself in perspective, straight
// ahead in an orthographic view (scaled like p, for the callers' tolerances).
fn view_ray(p: vec3<f32>) -> vec3<f32> {
    return select(p, vec3<f32>(0.0, 0.0, -length(p)), frame.orthographic != 0u);
}

// The width factor of lines and contours at view depth `depth` (RenderParams::width_by_distance).
fn width_at(depth: f32) -> f32 {
    let t = smoothstep(frame.width_from, frame.width_to, depth / frame.view_distance);
    return mix(1.0, frame.width_scale, t);
}

// An integer hash (PCG's output permutation).
fn hash(x: u32) -> u32 {
    var h = x * 747796405u + 2891336453u;
    h = ((h >> ((h >> 28u) + 4u)) ^ h) * 277803737u;
    return (h >> 22u) ^ h;
}

// A surface's colour (linear RGB) in the stroke target's 17 spare bits (gbuffer.wgsl), for the
// coloured styles: sRGB-encoded as 5, 6 and 5 bits (R, G, B), the low 9 above the top of z's
// 23 used bits, the high 7 above w's 24.
fn with_albedo(strokes: vec4<u32>, colour: vec3<f32>) -> vec4<u32> {
    let encoded = pow(clamp(colour, vec3<f32>(0.0), vec3<f32>(1.0)), vec3<f32>(1.0 / 2.2));
    let q = vec3<u32>(round(encoded * vec3<f32>(31.0, 63.0, 31.0)));
    let bits = (q.r << 11u) | (q.g << 5u) | q.b;
    return vec4<u32>(strokes.x, strokes.y, strokes.z | ((bits & 0x1ffu) << 23u), strokes.w | ((bits >> 9u) << 24u));
}

// The colour with_albedo stored, linear RGB.
fn albedo_of(strokes: vec4<u32>) -> vec3<f32> {
    let bits = (strokes.z >> 23u) | ((strokes.w >> 24u) << 9u);
    let q = vec3<f32>(f32(bits >> 11u), f32((bits >> 5u) & 63u), f32(bits & 31u));
    return pow(q / vec3<f32>(31.0, 63.0, 31.0), vec3<f32>(2.2));
}
