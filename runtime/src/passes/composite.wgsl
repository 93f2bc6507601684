// Composite (thesis 2.5): the paper albedo everywhere, the strokes on it after the brightness
// operator of 2.4.1 (x^exponent, the square root by default), and the contours as graphite:
// three copies of the contour image, each displaced by its own sine wave and drawn in its own
// grey (thesis 3.2), overlapping like short pencil lines; the paper's tooth shows through them.

@group(1) @binding(0) var interior_map: texture_2d<f32>;
@group(1) @binding(1) var contour_map: texture_2d<f32>;
@group(1) @binding(2) var clamp_sampler: sampler;
@group(1) @binding(3) var occlusion_map: texture_2d<f32>;
// The copies' sine displacements (composite.rs, wobble_table): x shifts per pixel row, then
// y shifts per pixel column.
@group(1) @binding(4) var<storage, read> wobble: array<vec4<f32>>;

// Darkness of the graphite outline at `pixel` (a pixel centre).
fn outline(pixel: vec2<f32>) -> f32 {
    let amplitude = frame.contour_wobble;
    let along_rows = wobble[u32(pixel.y)];
    let along_columns = wobble[u32(frame.viewport_size.y) + u32(pixel.x)];
    let greys = vec3<f32>(1.0, 0.7, 0.45);
    var light = 1.0;
    for (var i = 0; i < 3; i++) {
        let shift = amplitude * vec2<f32>(along_rows[i], along_columns[i]);
        let edge = textureSampleLevel(contour_map, clamp_sampler, (pixel + shift) * frame.pixel_size, 0.0).r;
        light *= 1.0 - greys[i] * edge;
    }
    return (1.0 - light) * frame.contour_darkness;
}

@group(2) @binding(0) var tam: texture_2d_array<f32>;
@group(2) @binding(1) var paper_albedo: texture_2d<f32>;
@group(2) @binding(2) var paper_relief: texture_2d<f32>;
@group(2) @binding(3) var repeat_sampler: sampler;

// The G-buffer's stroke frames, which carry each surface's colour for the coloured styles
// (frame.wgsl, albedo_of); read only where a surface was drawn.
@group(1) @binding(5) var stroke_map: texture_2d<u32>;

// Pipeline constants (composite.rs): whether the target is sRGB, whether this pipeline shows
// one intermediate image alone (frame.show says which), and whether the marks take each
// surface's colour (coloured pencil). Constants, not uniforms, because the software rasteriser
// runs the code under every branch, even one never taken.
override SRGB_TARGET: bool = true;
override SHOWS_ONE_IMAGE: bool = false;
override MATERIALS: bool = false;

const LUMINANCE: vec3<f32> = vec3<f32>(0.2126, 0.7152, 0.0722);

// The paper at a pixel (rgb, linear: the texture is sRGB) and its height (a: scene.rs packs
// the relief's height there): the baked albedo, or the style's colour shaded by the height.
fn paper_at(pixel: vec2<f32>) -> vec4<f32> {
    let baked = textureSampleLevel(paper_albedo, repeat_sampler, pixel / frame.paper_scale, 0.0);
    if (frame.paper_colour_set == 0u) {
        return baked;
    }
    let grain = 1.0 + frame.paper_grain * (baked.a - 0.5);
    return vec4<f32>(frame.paper_colour * grain, baked.a);
}

// Pigment over paper, a multiplicative (Beer–Lambert) glaze: the strokes of a pixel let
// `transmit` of the light through in graphite (a luminance); in colour they are a layer of the
// pigment `colour` as thick as gives that luminance, colour^t, so darker strokes are thicker
// and more saturated. A light pigment cannot get that dark by itself (white never does): the
// rest is a neutral darkening, as an illustrator deepens a light pencil's shadow with a darker
// one. The layer count is capped so a near-white pigment does not turn vivid.
fn glaze(colour: vec3<f32>, transmit: f32) -> vec3<f32> {
    let pigment = clamp(colour, vec3<f32>(0.02), vec3<f32>(1.0));
    let luminance = dot(pigment, LUMINANCE);
    let t = clamp(log(max(transmit, 1e-4)) / min(log(luminance), -1e-3), 0.0, 4.0);
    let layer = pow(pigment, vec3<f32>(t));
    return min(layer * (transmit / max(dot(layer, LUMINANCE), 1e-4)), vec3<f32>(1.0));
}

// Bare paper, where neither strokes nor contour lines can reach (composite.rs draws fs_main
// over the part of the frame the scene covers): what fs_main gives there.
@fragment
fn fs_paper(@builtin(position) position: vec4<f32>) -> @location(0) vec4<f32> {
    let paper = paper_at(position.xy).rgb;
    if (SRGB_TARGET) {
        return vec4<f32>(paper, 1.0);
    }
    return vec4<f32>(pow(paper, vec3<f32>(1.0 / 2.2)), 1.0);
}

@fragment
fn fs_main(@builtin(position) position: vec4<f32>) -> @location(0) vec4<f32> {
    let interior = textureLoad(interior_map, vec2<i32>(position.xy), 0);
    let paper_and_height = paper_at(position.xy);
    let paper = paper_and_height.rgb;
    // TAM values are greys as drawn on paper, i.e. display values: they darken the paper in
    // display space. With display ≈ linear^(1/2.2) that is one power in either space.
    var strokes = 1.0;
    if (interior.b > 0.0) {
        strokes = clamp(interior.r, 0.0, 1.0);
    }
    let interior_strokes = strokes;
    // Graphite sits on the paper's peaks: the outline is lighter in its valleys.
    let height = paper_and_height.a;
    let outline_light = 1.0 - outline(position.xy) * (0.6 + 0.8 * height);
    strokes *= outline_light;
    // One intermediate image alone, as grey, for tuning (RenderParams::show).
    if (SHOWS_ONE_IMAGE) {
        let show = frame.show;
        var grey = interior.g;
        if (show == 1u) {
            grey = 1.0 - outline(position.xy);
        } else if (show == 2u) {
            grey = pow(select(1.0, clamp(interior.r, 0.0, 1.0), interior.b > 0.0), frame.contrast_exponent);
        } else if (show == 3u) {
            grey = textureLoad(occlusion_map, vec2<i32>(position.xy) / 2, 0).r;
        }
        return vec4<f32>(vec3<f32>(select(grey, pow(grey, 2.2), SRGB_TARGET)), 1.0);
    }
    // Display values multiply, so in linear space it is one power of the strokes: the share
    // of the paper's light the marks let through.
    let power = 2.2 * frame.contrast_exponent;
    var linear: vec3<f32>;
    if (MATERIALS && interior.b > 0.0) {
        let colour = albedo_of(textureLoad(stroke_map, vec2<i32>(position.xy), 0));
        let lines = pow(max(outline_light, 0.0), power);
        let line_colour = mix(vec3<f32>(lines), glaze(colour, lines), frame.contour_tint);
        linear = paper * glaze(colour, pow(interior_strokes, power)) * line_colour;
    } else {
        // Marks of the lead's colour over the paper: black graphite multiplies the paper by
        // what they let through; a light lead on a dark paper is the blueprint's inversion.
        linear = mix(paper, frame.lead_colour, 1.0 - pow(max(strokes, 0.0), power));
    }
    if (SRGB_TARGET) {
        return vec4<f32>(linear, 1.0);
    }
    return vec4<f32>(pow(linear, vec3<f32>(1.0 / 2.2)), 1.0);
}
