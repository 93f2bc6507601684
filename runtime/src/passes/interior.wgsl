// Interior strokes (thesis 2.2.3–2.2.4, 3.3, 2.4.2), a screen pass over the G-buffer: the tone
// n·l picks two neighbouring TAM layers; each corner's stroke direction lays the TAM's +u along
// it, about its cell's centre (stroke_frame.wgsl), on the surface or on the screen
// (STROKE_SPACE); the three corners' lookups are blended by the barycentric coordinates.
// Strokes darken where they run up the paper's slope.

// StrokeSpace::code of the pipeline (interior.rs): 0 surface, 1 screen.
override STROKE_SPACE: u32;
// Whether the G-buffer wrote each surface's colour (RenderParams::colour.materials): the tone
// is then the light times the colour's luminance, so a dark part is hatched densely.
override MATERIALS: bool = false;

// Relative luminance of a linear RGB colour (Rec. 709).
const LUMINANCE: vec3<f32> = vec3<f32>(0.2126, 0.7152, 0.0722);

@group(1) @binding(0) var normal_map: texture_2d<f32>;
@group(1) @binding(1) var stroke_map: texture_2d<u32>;
// x: object id (low 16 bits), y: the depth-buffer value's bits (gbuffer.wgsl).
@group(1) @binding(2) var id_map: texture_2d<u32>;
@group(1) @binding(3) var occlusion_map: texture_2d<f32>;

@group(2) @binding(0) var tam: texture_2d_array<f32>;
@group(2) @binding(1) var paper_albedo: texture_2d<f32>;
@group(2) @binding(2) var paper_relief: texture_2d<f32>;
@group(2) @binding(3) var repeat_sampler: sampler;

// What the pass needs of each object this frame (renderer.rs, ObjectCells), by object id - 1.
struct ObjectCells {
    // view space -> mesh space, and back
    mesh_from_view: mat4x4<f32>,
    view_from_mesh: mat4x4<f32>,
    // clip-space centre of cell (0, 0, 0), and its change per cell along mesh x, y and z
    centre: vec4<f32>,
    step_x: vec4<f32>,
    step_y: vec4<f32>,
    step_z: vec4<f32>,
    // x: cell edge (mesh units)
    cell: vec4<f32>,
}

@group(3) @binding(0) var<storage, read> objects: array<ObjectCells>;

fn tone(i: u32) -> f32 {
    return frame.tones[i / 4u][i % 4u];
}

// The mean brightness of fractional TAM layer `layer`.
fn layer_brightness(layer: f32) -> f32 {
    let lower = u32(floor(layer));
    let upper = min(lower + 1u, frame.tam_layers - 1u);
    return mix(tone(lower), tone(upper), layer - floor(layer));
}

// Fractional TAM layer whose mean brightness is the wanted one: shade 1 is the lightest layer,
// shade 0 the darkest, linear in brightness between.
fn tone_layer(shade: f32) -> f32 {
    let count = frame.tam_layers;
    let lightest = tone(0u);
    let wanted = tone(count - 1u) + shade * (lightest - tone(count - 1u));
    for (var i = 1u; i < count; i++) {
        let lighter = tone(i - 1u);
        let darker = tone(i);
        if (wanted >= darker) {
            return f32(i - 1u) + clamp((lighter - wanted) / max(lighter - darker, 1e-6), 0.0, 1.0);
        }
    }
    return f32(count - 1u);
}

// A cell's pivot, in tiles (pixels / stroke scale). A centre behind the camera is taken at the
// near plane's distance, so that the cell still has one pivot.
fn cell_pivot(o: ObjectCells, cell: vec3<i32>) -> vec2<f32> {
    let c = vec3<f32>(cell);
    var clip = o.centre + c.x * o.step_x + c.y * o.step_y + c.z * o.step_z;
    clip.w = select(max(clip.w, frame.near), clip.w, frame.orthographic != 0u);
    let ndc = clip.xy / clip.w;
    return vec2<f32>(ndc.x * 0.5 + 0.5, 0.5 - ndc.y * 0.5) * frame.viewport_size / frame.stroke_scale;
}

// Brightness of TAM layer `layer` (fractional, tone_layer) at texture coordinates `uv`.
fn tam_value(uv: vec2<f32>, layer: f32, lod: f32) -> f32 {
    // Layer i of the TAM texture holds tones i and i + 1 (see scene.rs, tone_pairs).
    let lower = floor(layer);
    let pair = textureSampleLevel(tam, repeat_sampler, uv, i32(lower), max(lod, 0.0)).rg;
    return mix(pair.r, pair.g, layer - lower);
}

// The same with the texture-coordinate footprint of a pixel (their change per pixel in x and y),
// from which the sampler takes the mip level (surface_strokes.wgsl, footprint_at).
fn tam_value_grad(uv: vec2<f32>, layer: f32, ddx: vec2<f32>, ddy: vec2<f32>) -> f32 {
    let lower = floor(layer);
    let pair = textureSampleGrad(tam, repeat_sampler, uv, i32(lower), ddx, ddy).rg;
    return mix(pair.r, pair.g, layer - lower);
}

// The paper effect (thesis 2.4.2): a stroke darkens by `against`, how steeply it climbs the
// paper's height map where it crosses it (the paper normal points downhill, so a stroke against
// it climbs and leaves more graphite).
fn on_paper(value: f32, against: f32) -> f32 {
    let darkness = (1.0 - value) * clamp(1.0 + frame.paper_strength * against, 0.0, 2.0);
    return clamp(1.0 - darkness, 0.0, 1.0);
}

// stroke_space "screen": the paper lies on the screen; strokes are drawn left to right, as a
// hand would, so the effect has a side.
fn screen_paper(dir: vec2<f32>, paper_normal: vec2<f32>) -> f32 {
    return -dot(paper_normal, select(dir, -dir, dir.x < 0.0));
}

// stroke_space "screen" (thesis 2.2.3): the TAM turned onto the corner's screen direction about
// its cell's pivot, uv = R·(pixel / scale − pivot) + the cell's offset. uv changes by a
// rotation of (dx, dy) / scale per pixel: the same footprint everywhere, so one mip level
// (frame.tam_mip_level) serves every pixel and corner.
fn screen_value(dir: vec2<f32>, cell: vec3<i32>, o: ObjectCells, pixel: vec2<f32>, layer: f32, paper_normal: vec2<f32>) -> f32 {
    let p = pixel / frame.stroke_scale - cell_pivot(o, cell);
    let uv = vec2<f32>(dot(p, dir), dot(p, vec2<f32>(-dir.y, dir.x))) + cell_offset(cell, 0);
    return on_paper(tam_value(uv, layer, frame.tam_mip_level), screen_paper(dir, paper_normal));
}

// What a pixel's strokes come to: brightness (1 = bare paper) and, for the stroke_angle AOV,
// the screen direction of its heaviest corner.
struct Strokes {
    brightness: f32,
    dir: vec2<f32>,
}

// The corner of the largest barycentric weight (the lowest index of equal ones).
fn heaviest_corner(bary: vec3<f32>) -> u32 {
    if (bary.x >= bary.y && bary.x >= bary.z) {
        return 0u;
    }
    return select(2u, 1u, bary.y >= bary.z);
}

// stroke_space "screen": the three corners' lookups, on the screen's paper.
fn screen_strokes(packed: vec4<u32>, bary: vec3<f32>, codes: vec3<f32>, o: ObjectCells, near: vec3<i32>, pixel: vec2<f32>, layer: f32) -> Strokes {
    let relief = textureSampleLevel(paper_relief, repeat_sampler, pixel / frame.paper_scale, 0.0);
    let paper_normal = relief.xy * 2.0 - 1.0;
    var brightness = 0.0;
    for (var k = 0u; k < 3u; k++) {
        let cell = cell_near((packed.w >> (8u * k)) & 0xffu, near, SCREEN_RESIDUES);
        brightness += bary[k] * screen_value(direction_of(codes[k]), cell, o, pixel, layer, paper_normal);
    }
    return Strokes(brightness, direction_of(codes[heaviest_corner(bary)]));
}

// r: stroke brightness (1 = bare paper), g: shade n·l, b: coverage (1 on the model),
// a: the stroke line's screen angle (radians, y down, 0..π) at the heaviest corner.
@fragment
fn fs_main(@builtin(position) position: vec4<f32>) -> @location(0) vec4<f32> {
    let pixel = vec2<i32>(position.xy);
    let normal = textureLoad(normal_map, pixel, 0);
    if (normal.w == 0.0) {
        return vec4<f32>(1.0, 1.0, 0.0, 0.0);
    }
    let n = normalize(normal.xyz * 2.0 - 1.0);
    let ambient = frame.ambient;
    let diffuse = max(dot(n, frame.light_direction), 0.0);
    // Occlusion (half resolution) darkens the tone: more strokes in creases.
    let occlusion = textureLoad(occlusion_map, pixel / 2, 0).r;
    var shade = clamp(ambient + (1.0 - ambient) * diffuse, 0.0, 1.0) * mix(1.0, occlusion, frame.occlusion_strength);
    let packed = textureLoad(stroke_map, pixel, 0);
    if (MATERIALS) {
        // Tones are brightnesses as drawn (display values): the luminance's display value.
        shade *= pow(dot(albedo_of(packed), LUMINANCE), 1.0 / 2.2);
    }
    let layer = tone_layer(shade);
    let b = unpack2x16unorm(packed.y);
    let bary = vec3<f32>(b, max(1.0 - b.x - b.y, 0.0));
    let codes = vec3<f32>(unpack2x16unorm(packed.x), unpack2x16unorm(packed.z).x) * 4.0;
    // The pixel's own cell, near its corners' (stroke_frame.wgsl).
    let ids = textureLoad(id_map, pixel, 0);
    let o = objects[(ids.x & 0xffffu) - 1u];
    let p_view = view_position_at(position.xy, bitcast<f32>(ids.y));
    let near = cell_of((o.mesh_from_view * vec4<f32>(p_view, 1.0)).xyz, o.cell.x);
    var strokes: Strokes;
    if (STROKE_SPACE == 1u) {
        strokes = screen_strokes(packed, bary, codes, o, near, position.xy, layer);
    } else {
        strokes = surface_strokes(packed, bary, codes, o, near, p_view, n, layer);
    }
    let angle = atan2(strokes.dir.y, strokes.dir.x);
    let line_angle = select(angle, angle + 3.14159265, angle < 0.0);
    return vec4<f32>(strokes.brightness / max(bary.x + bary.y + bary.z, 1e-6), shade, 1.0, line_angle);
}
