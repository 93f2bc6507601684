// Each corner's stroke frame, as the G-buffer hands it to the interior pass: the screen
// direction of its baked stroke direction, and the cell whose pivot its texture turns about.
//
// Each corner's texture is the TAM turned onto its stroke direction about a pivot. Pivots are
// the projected centres of model-space cells, shared by the vertices in a cell: within a cell a
// triangle's three patterns nearly coincide, so strokes run on across triangles, yet they never
// drift far from their pivot, where slightly different rotations would beat (moiré). Being
// fixed on the model, pivots move with it: no sliding, no popping.
//
// A corner's cell travels through interpolation as a residue, its coordinates modulo 5; the
// interior pass takes the cell of that residue within -2..2 of the pixel's own cell along each
// axis. That is the corner's cell because cells are at least as long as the longest edge
// (renderer.rs, prepare), so no triangle spans more than two cells along an axis.

fn cell_of(mesh_position: vec3<f32>, cell_size: f32) -> vec3<i32> {
    return vec3<i32>(floor(mesh_position / cell_size));
}

// `%` is taken on unsigned values only: GLSL leaves `%` of a negative int undefined, and wgpu's
// GL backend turned negative cells into other cells (another stroke pattern than Vulkan's).
// RESIDUE_BIAS, a multiple of 5, makes every cell within ±1.3e9 of the origin non-negative.
const RESIDUE_BIAS: i32 = 1342177280;

// 0..124
fn cell_residue(cell: vec3<i32>) -> u32 {
    let m = vec3<u32>(cell + RESIDUE_BIAS) % 5u;
    return m.x + 5u * (m.y + 5u * m.z);
}

// The cell of residue `residue` nearest to `near`.
fn cell_near(residue: u32, near: vec3<i32>) -> vec3<i32> {
    let m = vec3<i32>(vec3<u32>(residue, residue / 5u, residue / 25u) % 5u);
    // (m - near) mod 5, moved to -2..2.
    let step = vec3<u32>(m - near + RESIDUE_BIAS) % 5u;
    return near + vec3<i32>((step + 2u) % 5u) - 2;
}

// A fixed pseudo-random texture offset per cell, so neighbouring cells' patterns do not line up.
fn cell_offset(cell: vec3<i32>) -> vec2<f32> {
    let c = vec3<u32>(cell) * vec3<u32>(0x8da6b343u, 0xd8163841u, 0xcb1ab31fu);
    let h = hash(c.x ^ c.y ^ c.z);
    return vec2<f32>(f32(h & 0xffffu), f32(h >> 16u)) / 65536.0;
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
