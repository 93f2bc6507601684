// Each corner's stroke frame, as the G-buffer hands it to the interior pass: its baked stroke
// direction, and the cell whose pivot its texture turns about. The direction travels as one
// number: for stroke_space "screen" the diamond angle of its screen direction (direction_code),
// for "surface" its angle in the tangent frame of the corner's normal (tangent_frame), which
// does not change with the camera.
//
// Each corner's texture is the TAM turned onto its stroke direction about a pivot: the centre of
// a model-space cell shared by the vertices in it (on the screen, its projection). Within a cell
// a triangle's three patterns nearly coincide, so strokes run on across triangles, yet they
// never drift far from their pivot, where slightly different rotations would beat (moiré).
// They coincide only where the corners' directions point the same way (a pattern turned half a
// turn is another pattern): the bake combs the field's signs so that they do, but at the cuts
// between its singularities.
//
// A corner's cell travels through interpolation as a residue, its coordinates modulo m; the
// interior pass takes the cell of that residue nearest the pixel's own cell along each axis.
// That is the corner's cell because cells are at least as long as the longest edge (renderer.rs,
// prepare), so no triangle spans more than two cells along an axis and the pixel's cell is
// within one of the corner's. stroke_space "screen" uses m = 5, which also takes a pixel's cell
// found a cell off; "surface" uses m = 3, to leave room in the corner's number for the axis of
// its tangent frame (gbuffer.wgsl, corner_value).

fn cell_of(mesh_position: vec3<f32>, cell_size: f32) -> vec3<i32> {
    return vec3<i32>(floor(mesh_position / cell_size));
}

// `%` is taken on unsigned values only: GLSL leaves `%` of a negative int undefined, and wgpu's
// GL backend turned negative cells into other cells (another stroke pattern than Vulkan's).
// RESIDUE_BIAS, a multiple of 3 and 5, makes every cell within ±1.3e9 of the origin non-negative.
const RESIDUE_BIAS: i32 = 1342177275;

// The residue modulus of each stroke space.
const SURFACE_RESIDUES: u32 = 3u;
const SCREEN_RESIDUES: u32 = 5u;

fn residue_modulus() -> u32 {
    return select(SURFACE_RESIDUES, SCREEN_RESIDUES, frame.stroke_space == 1u);
}

// 0..m³ - 1
fn cell_residue(cell: vec3<i32>, m: u32) -> u32 {
    let r = vec3<u32>(cell + RESIDUE_BIAS) % m;
    return r.x + m * (r.y + m * r.z);
}

// The cell of residue `residue` nearest to `near`.
fn cell_near(residue: u32, near: vec3<i32>, m: u32) -> vec3<i32> {
    let r = vec3<i32>(vec3<u32>(residue, residue / m, residue / (m * m)) % m);
    // (r - near) mod m, moved to -m/2..m/2.
    let step = vec3<u32>(r - near + RESIDUE_BIAS) % m;
    let half = m / 2u;
    return near + vec3<i32>((step + half) % m) - i32(half);
}

// A fixed pseudo-random texture offset per cell and octave (interior.wgsl), so that neighbouring
// cells' patterns, and one cell's two octaves, do not line up.
fn cell_offset(cell: vec3<i32>, octave: i32) -> vec2<f32> {
    let c = vec3<u32>(cell) * vec3<u32>(0x8da6b343u, 0xd8163841u, 0xcb1ab31fu);
    let h = hash(c.x ^ c.y ^ c.z ^ (u32(octave) * 0x9e3779b9u));
    return vec2<f32>(f32(h & 0xffffu), f32(h >> 16u)) / 65536.0;
}

// Unit direction, in pixels (y down), in which the projection of p moves along d.
fn screen_direction(p_view: vec4<f32>, d_view: vec4<f32>) -> vec2<f32> {
    let c = frame.projection * p_view;
    let dc = frame.projection * d_view;
    // d/dt of c.xy / c.w, up to the positive factor 1 / c.w².
    let ndc = dc.xy * c.w - c.xy * dc.w;
    let pixels = vec2<f32>(ndc.x * frame.viewport_size.x, -ndc.y * frame.viewport_size.y);
    let len = length(pixels);
    let size = (length(dc.xy) * abs(c.w) + length(c.xy) * abs(dc.w)) * (frame.viewport_size.x + frame.viewport_size.y);
    if (len <= 1e-6 * size || len == 0.0) {
        // Seen end-on: any direction will do.
        return vec2<f32>(1.0, 0.0);
    }
    return pixels / len;
}

// A unit screen direction as one number in 0..4, its diamond angle: 1 + y / (|x| + |y|) for
// x >= 0, 3 - y / (|x| + |y|) for x < 0, continuous but at (0, -1).
fn direction_code(d: vec2<f32>) -> f32 {
    let t = d.y / max(abs(d.x) + abs(d.y), 1e-6);
    return select(1.0 + t, 3.0 - t, d.x < 0.0);
}

fn direction_of(code: f32) -> vec2<f32> {
    let flipped = code > 2.0;
    let t = clamp(select(code - 1.0, 3.0 - code, flipped), -1.0, 1.0);
    let d = normalize(vec2<f32>(1.0 - abs(t), t));
    return select(d, vec2<f32>(-d.x, d.y), flipped);
}

// A tangent frame of unit normal n (mesh space) built on the coordinate axis most nearly
// perpendicular to n (`axis`: 0 x, 1 y, 2 z), so that it is well defined: that axis is at least
// 54.7° from n. Corners pass the axis on, and the interior pass builds the frame at each pixel's
// own normal on the same axis, so a corner's angle means the same direction all over its
// triangles.
fn nearest_perpendicular_axis(n: vec3<f32>) -> u32 {
    let a = abs(n);
    if (a.x <= a.y && a.x <= a.z) {
        return 0u;
    }
    return select(2u, 1u, a.y <= a.z);
}

struct TangentFrame {
    e1: vec3<f32>,
    e2: vec3<f32>,
}

fn tangent_frame(n: vec3<f32>, axis: u32) -> TangentFrame {
    var a = vec3<f32>(0.0);
    a[axis] = 1.0;
    let e1 = normalize(a - n * dot(n, a));
    return TangentFrame(e1, cross(n, e1));
}

const TAU: f32 = 6.283185307179586;

// The angle of direction d in frame f, as a code in 0..4 like direction_code's.
fn tangent_code(d: vec3<f32>, f: TangentFrame) -> f32 {
    let angle = atan2(dot(d, f.e2), dot(d, f.e1));
    return fract(angle / TAU) * 4.0;
}

fn tangent_of(code: f32, f: TangentFrame) -> vec3<f32> {
    let angle = code * (TAU / 4.0);
    return cos(angle) * f.e1 + sin(angle) * f.e2;
}
