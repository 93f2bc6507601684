// G-buffer: depth, view-space normal, object id, and for the interior pass each
// corner's stroke frame (screen direction of its baked stroke direction, texture coordinates)
// with the fragment's barycentric coordinates.
//
// wgpu has no geometry shader, so a fragment cannot read its triangle's three corners. Instead,
// every vertex has a colour k in {0, 1, 2}, the three corners of a triangle always differing
// (vertices are copied where needed, see corners.rs), and writes its values into slot k, scaled
// by its barycentric weight: interpolation then gives slot k = b_k · value_k at every fragment,
// from which value_k is recovered by dividing by b_k, itself the slot's w (its value is 1).
// A vertex writes the same in every triangle, so the draw is indexed and each vertex is shaded
// once, not once per triangle. No flat varyings of other corners needed.

struct Object {
    model_view: mat4x4<f32>,
    normal_view: mat4x4<f32>,
    // x: object id (1-based; 0 is the background)
    id: vec4<u32>,
    // x: edge of the cells (model units) whose vertices share one stroke pattern
    strokes: vec4<f32>,
}

struct Vertex {
    // w: the corner colour (0, 1 or 2)
    position: vec4<f32>,
    normal: vec4<f32>,
    // xyz: baked stroke direction (model space), w: its confidence weight
    direction: vec4<f32>,
}

@group(1) @binding(0) var<uniform> object: Object;
@group(1) @binding(1) var<storage, read> vertices: array<Vertex>;

// Four interpolated vectors: the software rasteriser's cost goes with their number.
struct Varyings {
    @builtin(position) clip: vec4<f32>,
    @location(0) normal: vec3<f32>,
    // Per corner k, scaled by its barycentric weight b_k (zero in the other corners' slots):
    // x = the stroke's screen direction as one number (direction_code), yz = the phase q_k of
    // its texture coordinates, w = 1, so that w interpolates to b_k itself.
    @location(1) corner0: vec4<f32>,
    @location(2) corner1: vec4<f32>,
    @location(3) corner2: vec4<f32>,
}

// A unit direction as one number that survives interpolation and division by b_k: its diamond
// angle t = y / (|x| + |y|) in -1..1 for x >= 0, and t + 4 for x < 0 (in 3..5).
fn direction_code(d: vec2<f32>) -> f32 {
    let t = d.y / max(abs(d.x) + abs(d.y), 1e-6);
    return select(t, t + 4.0, d.x < 0.0);
}

fn direction_of(code: f32) -> vec2<f32> {
    let flipped = code > 2.0;
    let t = clamp(select(code, code - 4.0, flipped), -1.0, 1.0);
    let d = normalize(vec2<f32>(1.0 - abs(t), t));
    return select(d, vec2<f32>(-d.x, d.y), flipped);
}

// Unit direction, in pixels (y down), in which the projection of p moves along d.
fn screen_direction(p_view: vec4<f32>, d_view: vec4<f32>) -> vec2<f32> {
    let c = frame.projection * p_view;
    let dc = frame.projection * d_view;
    // d/dt of c.xy / c.w, up to the positive factor 1 / c.w².
    let ndc = dc.xy * c.w - c.xy * dc.w;
    let pixels = vec2<f32>(ndc.x * frame.viewport.x, -ndc.y * frame.viewport.y);
    let len = length(pixels);
    let size = (length(dc.xy) * abs(c.w) + length(c.xy) * abs(dc.w)) * (frame.viewport.x + frame.viewport.y);
    if (len <= 1e-6 * size || len == 0.0) {
        // Seen end-on: any direction will do.
        return vec2<f32>(1.0, 0.0);
    }
    return pixels / len;
}

fn hash(x: u32) -> u32 {
    var h = x * 747796405u + 2891336453u;
    h = ((h >> ((h >> 28u) + 4u)) ^ h) * 277803737u;
    return (h >> 22u) ^ h;
}

// A fixed pseudo-random texture offset per cell, so neighbouring cells' patterns do not line up.
fn cell_offset(cell: vec3<i32>) -> vec2<f32> {
    let h = hash(u32(cell.x) ^ hash(u32(cell.y) ^ hash(u32(cell.z))));
    return vec2<f32>(f32(h & 0xffffu), f32(h >> 16u)) / 65536.0;
}

fn to_screen(clip: vec4<f32>) -> vec2<f32> {
    return (clip.xy / clip.w * vec2<f32>(0.5, -0.5) + 0.5) * frame.viewport.xy;
}

@vertex
fn vs_main(@builtin(vertex_index) vertex: u32) -> Varyings {
    let v = vertices[vertex];
    let corner = u32(v.position.w);
    let p_view = object.model_view * vec4<f32>(v.position.xyz, 1.0);
    let d_view = object.model_view * vec4<f32>(v.direction.xyz, 0.0);
    let clip = frame.projection * p_view;
    let dir = screen_direction(p_view, d_view);
    // The vertex's texture is the TAM turned onto `dir` about a pivot: uv = R·(pixel) / scale − q.
    // Pivots are the projected centres of model-space cells, shared by the vertices in a cell:
    // within a cell the three patterns of a triangle nearly coincide, so strokes run on across
    // triangles, yet they never drift far from their pivot, where slightly different rotations
    // would beat (moiré). Being fixed on the model, pivots move with it: no sliding, no popping.
    let cell_size = object.strokes.x;
    let cell = vec3<i32>(floor(v.position.xyz / cell_size));
    let centre = object.model_view * vec4<f32>((vec3<f32>(cell) + 0.5) * cell_size, 1.0);
    let centre_clip = frame.projection * centre;
    var pivot = to_screen(clip);
    if (centre_clip.w > 1e-6 * abs(clip.w)) {
        pivot = to_screen(centre_clip);
    }
    let scale = 1.0 / frame.stroke.x;
    let q = vec2<f32>(dot(pivot, dir), dot(pivot, vec2<f32>(-dir.y, dir.x))) * scale - cell_offset(cell);
    var bary = vec3<f32>(0.0);
    bary[corner] = 1.0;
    let slot = vec4<f32>(direction_code(dir), q, 1.0);
    var out: Varyings;
    out.clip = clip;
    out.normal = (object.normal_view * vec4<f32>(v.normal.xyz, 0.0)).xyz;
    out.corner0 = slot * bary.x;
    out.corner1 = slot * bary.y;
    out.corner2 = slot * bary.z;
    return out;
}

struct Targets {
    // view-space normal facing the camera, as n * 0.5 + 0.5; a = 1 where there is a surface
    @location(0) normal: vec4<f32>,
    // low 16 bits: object id; high 16 bits: the facet's own normal, octahedral, 8 + 8 bits
    // (contours find creases with it even where the smooth shading normal hides them)
    @location(1) id: u32,
    // x: the three corners' stroke lines, 10 bits each (packed_line); y: barycentrics b0, b1
    // (unorm16);
    // z, w: texture coordinates (fractional, unorm16 pairs) of corners 0 and 1
    @location(2) strokes: vec4<u32>,
    // texture coordinates of corner 2
    @location(3) strokes_uv2: u32,
}

// View-space position of a fragment, from its window coordinates and depth.
fn view_position(fragment: vec4<f32>) -> vec3<f32> {
    let near = frame.clip.x;
    let far = frame.clip.y;
    let linear = near * far / (far - fragment.z * (far - near));
    let ndc = vec2<f32>(fragment.x * frame.viewport.z * 2.0 - 1.0, 1.0 - fragment.y * frame.viewport.w * 2.0);
    return vec3<f32>(ndc.x * linear / frame.projection[0][0], ndc.y * linear / frame.projection[1][1], -linear);
}

// The triangle's own normal, facing the camera.
fn facet_normal(fragment: vec4<f32>) -> vec3<f32> {
    let p = view_position(fragment);
    var n = normalize(cross(dpdx(p), dpdy(p)));
    if (dot(n, p) > 0.0) {
        n = -n;
    }
    return n;
}

// A unit vector in 16 bits (octahedral map, 8 bits a coordinate).
fn pack_octahedral(n: vec3<f32>) -> u32 {
    var e = n.xy / (abs(n.x) + abs(n.y) + abs(n.z));
    if (n.z < 0.0) {
        e = (1.0 - abs(e.yx)) * select(vec2<f32>(-1.0), vec2<f32>(1.0), e >= vec2<f32>(0.0));
    }
    let q = vec2<u32>(round(clamp(e * 0.5 + 0.5, vec2<f32>(0.0), vec2<f32>(1.0)) * 255.0));
    return q.x | (q.y << 8u);
}

// A stroke's line direction in 10 bits, without trigonometry: turned to x >= 0 (a line has no
// sign), then its diamond angle y / (x + |y|), in -1..1, monotone in the angle. The interior pass
// decodes it as normalize(1 - |t|, t).
fn packed_line(d: vec2<f32>) -> u32 {
    var line = d;
    if (line.x < 0.0) {
        line = -line;
    }
    let t = line.y / max(line.x + abs(line.y), 1e-6);
    return min(u32(round((t * 0.5 + 0.5) * 1023.0)), 1023u);
}

// Corner k's stroke direction and texture coordinates at this pixel (wrapped into the tile),
// from its slot; none where its weight b_k = slot.w vanishes.
struct Corner {
    dir: vec2<f32>,
    uv: vec2<f32>,
}

fn corner_at(slot: vec4<f32>, pixel: vec2<f32>) -> Corner {
    if (slot.w < 1e-5) {
        return Corner(vec2<f32>(1.0, 0.0), vec2<f32>(0.0));
    }
    let value = slot.xyz / slot.w;
    let dir = direction_of(value.x);
    let uv = vec2<f32>(dot(pixel, dir), dot(pixel, vec2<f32>(-dir.y, dir.x))) / frame.stroke.x - value.yz;
    return Corner(dir, fract(uv));
}

@fragment
fn fs_main(in: Varyings, @builtin(front_facing) front: bool) -> Targets {
    var n = normalize(in.normal);
    // Open meshes show their inside: light it as the side that faces the camera.
    if (!front) {
        n = -n;
    }
    let pixel = in.clip.xy;
    var out: Targets;
    out.normal = vec4<f32>(n * 0.5 + 0.5, 1.0);
    out.id = (object.id.x & 0xffffu) | (pack_octahedral(facet_normal(in.clip)) << 16u);
    let c0 = corner_at(in.corner0, pixel);
    let c1 = corner_at(in.corner1, pixel);
    let c2 = corner_at(in.corner2, pixel);
    out.strokes = vec4<u32>(
        packed_line(c0.dir) | (packed_line(c1.dir) << 10u) | (packed_line(c2.dir) << 20u),
        pack2x16unorm(vec2<f32>(in.corner0.w, in.corner1.w)),
        pack2x16unorm(c0.uv),
        pack2x16unorm(c1.uv),
    );
    out.strokes_uv2 = pack2x16unorm(c2.uv);
    return out;
}
