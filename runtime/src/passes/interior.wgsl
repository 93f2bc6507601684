// Interior strokes (thesis 2.2.3–2.2.4, 3.3, 2.4.2), a screen pass over the G-buffer: the tone
// n·l picks two neighbouring TAM layers; each corner's stroke direction lays the TAM's +u along
// it, about its cell's centre (stroke_frame.wgsl), on the surface or on the screen
// (STROKE_SPACE); the three corners' lookups are blended by the barycentric coordinates.
// Strokes darken where they run up the paper's slope.

// StrokeSpace::code of the pipeline (interior.rs): 0 surface, 1 screen.
override STROKE_SPACE: u32;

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
    clip.w = max(clip.w, frame.near);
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
// from which the sampler takes the mip level, and the anisotropy where the surface is slanted.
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

// How far the surface point under a pixel moves per pixel step in x and in y, on the tangent
// plane of normal n at view-space point p: the footprint that the TAM lookups filter over.
struct Footprint {
    x: vec3<f32>,
    y: vec3<f32>,
}

fn footprint_at(p: vec3<f32>, n: vec3<f32>) -> Footprint {
    // The steps at p's depth across the view ray, then slid along the ray onto the plane.
    let depth = -p.z;
    let rx = vec3<f32>(2.0 * depth / (frame.projection[0][0] * frame.viewport_size.x), 0.0, 0.0);
    let ry = vec3<f32>(0.0, -2.0 * depth / (frame.projection[1][1] * frame.viewport_size.y), 0.0);
    // n faces the camera, so n·p < 0; nearly edge-on it is held off 0 (a footprint of about a
    // thousand pixels, the TAM's coarsest level).
    let np = min(dot(n, p), -1e-3 * length(p));
    return Footprint(rx - p * (dot(n, rx) / np), ry - p * (dot(n, ry) / np));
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
        let cell = cell_near((packed.w >> (8u * k)) & 0xffu, near, 5u);
        brightness += bary[k] * screen_value(direction_of(codes[k]), cell, o, pixel, layer, paper_normal);
    }
    return Strokes(brightness, direction_of(codes[heaviest_corner(bary)]));
}

// stroke_space "surface": the TAM in each corner's tangent plane about its cell's model-space
// centre, glued to the model.
//
// A corner's direction is its angle in the tangent frame of the pixel's own normal (mesh space),
// the frame the G-buffer measured it in at the corner's normal: the same direction there,
// turning smoothly with the normal in between, and the same whatever the camera.
//
// Tiles of 2^i mesh units (octave i) would grow and shrink on screen with the distance, so each
// pixel takes the two octaves whose tiles are nearest the stroke scale on screen and blends them
// (Bénard et al. 2011's "infinite zoom"), each filtered over the pixel's footprint. Praun's TAM
// keeps its strokes' width and spacing on screen at every mip level, so marks keep their size
// at any distance and appear or fade as the weights turn, never popping. (A blend over the
// middle half of each octave only, so that half of the pixels need one octave, cost llvmpipe as
// much and let the strokes change faster under a dolly.)
//
// The paper's tooth is glued to the marks too: each lookup reads the paper's height map at the
// same surface point, in the TAM's frame, where strokes run along +u. (Blending the corners'
// coordinates for one paper lookup an octave instead aliased where a triangle spans two cells.) A tooth fixed on the screen would flicker through marks that stay on the model;
// the bare paper around them stays on the screen, as a sheet does.
fn surface_strokes(packed: vec4<u32>, bary: vec3<f32>, codes: vec3<f32>, o: ObjectCells, near: vec3<i32>, p_view: vec3<f32>, n: vec3<f32>, layer: f32) -> Strokes {
    let to_mesh = mat3x3<f32>(o.mesh_from_view[0].xyz, o.mesh_from_view[1].xyz, o.mesh_from_view[2].xyz);
    let to_view = mat3x3<f32>(o.view_from_mesh[0].xyz, o.view_from_mesh[1].xyz, o.view_from_mesh[2].xyz);
    let footprint = footprint_at(p_view, n);
    // The pixel's size in mesh units, and the octave whose tiles show at the stroke scale: the
    // finer one (i) shows at 1..1/2 of it, the coarser (i + 1) at 2..1.
    let pixel_size = 2.0 * -p_view.z / (frame.projection[1][1] * frame.viewport_size.y) * length(o.mesh_from_view[0].xyz);
    let octave = log2(frame.stroke_scale * pixel_size);
    let i = floor(octave);
    let coarse_weight = octave - i;
    var at: SurfacePoint;
    at.p = (o.mesh_from_view * vec4<f32>(p_view, 1.0)).xyz;
    // The surface's own normal in mesh space (normals go back by the transpose of to_view), not
    // the one turned to face the camera.
    let facing = select(-1.0, 1.0, ((packed.z >> 22u) & 1u) == 1u);
    at.n = normalize(transpose(to_view) * n) * facing;
    at.step_x = to_mesh * footprint.x;
    at.step_y = to_mesh * footprint.y;
    at.octave = i32(i);
    at.scale = exp2(-i);
    at.weights = vec2<f32>(1.0 - coarse_weight, coarse_weight);
    at.layer = layer;
    at.cell = o.cell.x;
    // Unrolled: llvmpipe keeps arrays indexed in a loop in memory.
    let c0 = surface_corner(at, codes.x, (packed.z >> 16u) & 3u, cell_near(packed.w & 0xffu, near, 3u));
    let c1 = surface_corner(at, codes.y, (packed.z >> 18u) & 3u, cell_near((packed.w >> 8u) & 0xffu, near, 3u));
    let c2 = surface_corner(at, codes.z, (packed.z >> 20u) & 3u, cell_near((packed.w >> 16u) & 0xffu, near, 3u));
    let brightness = dot(bary, vec3<f32>(c0.brightness, c1.brightness, c2.brightness));
    let heaviest = heaviest_corner(bary);
    let along = select(select(c2.along, c1.along, heaviest == 1u), c0.along, heaviest == 0u);
    let dir = screen_direction(vec4<f32>(p_view, 1.0), vec4<f32>(to_view * along, 0.0));
    return Strokes(brightness, dir);
}

// What surface_corner needs of the pixel (mesh space).
struct SurfacePoint {
    p: vec3<f32>,
    n: vec3<f32>,
    // the footprint (footprint_at)
    step_x: vec3<f32>,
    step_y: vec3<f32>,
    // the finer octave, 2^-octave, and the two octaves' weights
    octave: i32,
    scale: f32,
    weights: vec2<f32>,
    layer: f32,
    // cell edge
    cell: f32,
}

// One corner's strokes on paper, and its direction (for the AOV).
struct SurfaceCorner {
    brightness: f32,
    along: vec3<f32>,
}

fn surface_corner(at: SurfacePoint, code: f32, axis: u32, cell: vec3<i32>) -> SurfaceCorner {
    let along = tangent_of(code, tangent_frame(at.n, axis));
    let across = cross(at.n, along);
    let offset = at.p - (vec3<f32>(cell) + 0.5) * at.cell;
    let d = vec2<f32>(dot(offset, along), dot(offset, across));
    let dx = vec2<f32>(dot(at.step_x, along), dot(at.step_x, across));
    let dy = vec2<f32>(dot(at.step_y, along), dot(at.step_y, across));
    var brightness = 0.0;
    if (at.weights.x > 0.0) {
        let uv = d * at.scale + cell_offset(cell, at.octave);
        brightness += at.weights.x * surface_octave(uv, dx * at.scale, dy * at.scale, at.layer);
    }
    if (at.weights.y > 0.0) {
        let s = 0.5 * at.scale;
        let uv = d * s + cell_offset(cell, at.octave + 1);
        brightness += at.weights.y * surface_octave(uv, dx * s, dy * s, at.layer);
    }
    // Two independent patterns averaged have less contrast than either: scale the difference
    // from the tone back up (Bénard et al. 2011's contrast compensation), so that strokes stay
    // as crisp half-way between octaves as on one.
    let mean = layer_brightness(at.layer);
    let restored = mean + (brightness - mean) * inverseSqrt(dot(at.weights, at.weights));
    return SurfaceCorner(clamp(restored, 0.0, 1.0), along);
}

// One octave of one corner: the TAM at coordinates uv (footprint ddx, ddy) on the paper's tooth
// at the same place.
fn surface_octave(uv: vec2<f32>, ddx: vec2<f32>, ddy: vec2<f32>, layer: f32) -> f32 {
    let to_paper = frame.stroke_scale / frame.paper_scale;
    let relief = textureSampleGrad(paper_relief, repeat_sampler, uv * to_paper, ddx * to_paper, ddy * to_paper);
    return on_paper(tam_value_grad(uv, layer, ddx, ddy), -(relief.x * 2.0 - 1.0));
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
    let shade = clamp(ambient + (1.0 - ambient) * diffuse, 0.0, 1.0) * mix(1.0, occlusion, frame.occlusion_strength);
    let layer = tone_layer(shade);
    let packed = textureLoad(stroke_map, pixel, 0);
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
